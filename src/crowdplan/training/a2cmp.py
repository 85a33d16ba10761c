"""A2CMP, Algorithm 3 with the parameters of Table 2.

theta (``behaviour``) acts; theta' (``learner``) learns. Where each line of
Algorithm 3 runs (the episode loop, lines 5 and 28, is
:meth:`TrainingLoop.reinforcement_learning`):

- lines 1-3, :meth:`A2CMPTrainer.imitation`: demonstrations D by a trained DVL;
  actor and critic imitate them (cross-entropy on DVL's action labels,
  regression on discounted returns); theta <- theta'. Line 4's memory E starts
  empty. ``a2cmp.imitation = false`` skips the phase (the paper's ablation).
- lines 6-11, :meth:`A2CMPTrainer.act`: one episode of theta sampling from pi.
- lines 12-13, :meth:`A2CMPTrainer.store`: if the episode qualified, each step
  into E as <s, a, V(s)>, V(s) = r + gamma^(dt v_pref) V'(s'; theta'_v) (Eq. 19
  read at the next state, 0 after a terminal state).
- lines 16-26, :meth:`A2CMPTrainer.optimise`: N minibatches of L;
  A = V(s) - V'(s) (Eq. 21); theta' minimises L_pi + lambda L_v (Eq. 26).
- line 27, :meth:`A2CMPTrainer.sync`: theta <- theta' every K episodes.

With ``a2cmp.map_aware`` the networks act through
:class:`~crowdplan.policies.map_aware.MapAware` and learn from what it showed
them (route subgoal, obstacle edges as entities), each state padded to one width
so that minibatches of mixed crowd sizes stack; ``a2cmp.mixture = "suite"`` draws
each episode in a cell of the benchmark suite (:mod:`crowdplan.training.mixture`).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.base import ActionValuePolicy, Policy
from crowdplan.policies.features import joint_state
from crowdplan.policies.map_aware import MapAware
from crowdplan.policies.networks import ActorCriticNet, build_network
from crowdplan.rollout import Case, EpisodeRecord, run_episodes
from crowdplan.training.a2cmp_state import load_state, save_state
from crowdplan.training.common import (
    check_finite,
    episode_metrics,
    progress_bar,
    qualified,
    setup_threads,
    stream_seed,
    transitions,
)
from crowdplan.training.experience_updates import supported, update_per_experience
from crowdplan.training.imitation import (
    collect_demonstrations,
    demonstration_arrays,
    imitate_actor_critic,
    only_timeouts,
)
from crowdplan.training.loop import TrainingLoop
from crowdplan.training.losses import a2cmp_losses, lambda_returns
from crowdplan.training.memory import ReplayMemory
from crowdplan.training.mixture import Mixture, seen_transitions, state_width
from crowdplan.training.warm_start import copy_warm_start, warm_start_source
from crowdplan.types import Outcome


class A2CMPTrainer(TrainingLoop):
    """Algorithm 3. ``teacher`` is the trained DVL policy that provides demonstrations D."""

    def __init__(
        self,
        cfg: Config,
        run_dir: str | Path,
        teacher: Policy | None = None,
        resume: bool = False,
        overwrite: bool = False,
        progress: bool = True,
        run_info: dict | None = None,
        workers: int = 1,
    ) -> None:
        """``run_info``: a new run's run.json entries (teacher); ``workers``: demonstration processes."""
        self.cfg, self.ac = cfg, cfg.a2cmp
        self.schedule, self.label = cfg.a2cmp, "a2cmp"
        algo = "a2cmp" if self.ac.imitation else "a2cmp_noil"
        start = warm_start_source(cfg) if self.ac.init_from and not resume else None  # before any folder
        self.run_dir = self.open_run_dir(run_dir, cfg, algo, resume, overwrite, run_info)
        self.teacher = teacher
        self.progress, self.workers = progress, workers
        setup_threads(cfg.seed)
        self.actions = ActionSet(cfg.actions, cfg.sim)
        self.mixture = Mixture(cfg) if self.ac.mixture == "suite" else None
        self.width = d = state_width(cfg, self.mixture)  # every stored state is padded to this many values
        self.learner = build_network(self.ac.encoder, d, self.actions.n, self.ac.hidden_sizes)  # theta', theta'_v
        self.behaviour = copy.deepcopy(self.learner)  # theta, theta_v
        self.optimizer: torch.optim.Optimizer
        if self.ac.rl_optimizer == "sgd":
            self.optimizer = torch.optim.SGD(self.learner.parameters(), lr=self.ac.lr, momentum=0.9)
        else:
            self.optimizer = torch.optim.Adam(self.learner.parameters(), lr=self.ac.lr)
        self.memory = ReplayMemory(
            self.ac.memory_capacity,
            {
                "state": ((d,), "float32"),
                "action": ((), "int64"),
                "target": ((), "float32"),
                "behaviour_prob": ((), "float32"),
            },
        )
        self.rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 21]))
        self.stage = "il" if self.ac.imitation else "rl"
        self.episode, self.best, self.elapsed_s, self.il_summary = 0, None, 0.0, None
        self.stream = stream_seed(cfg.seed, "a2cmp_rl" if self.ac.imitation else "a2cmp_noil_rl")
        self.note_missing_checkpoint(resume)
        if resume and (self.run_dir / "checkpoints" / "last.safetensors").is_file():
            self._load(self.run_dir / "checkpoints" / "last.safetensors")
        elif self.ac.init_from:
            src = start or warm_start_source(cfg)
            self.il_summary = copy_warm_start(src, self.learner, self.behaviour, self.ac.init_from)
            self.stage = "rl"
        if self.stage == "il" and teacher is None:
            raise ValueError("A2CMP with imitation needs a trained DVL teacher (or set a2cmp.imitation=false)")

    def _encode(self, robot, humans):
        return joint_state(robot, humans, self.ac.frame)

    def policy(self, mode: str = "greedy", net: ActorCriticNet | None = None) -> Policy:
        inner = A2CMPPolicy(net or self.learner, self.actions, self.ac.frame, mode=mode)
        return MapAware(inner) if self.ac.map_aware else inner

    def teacher_view(self) -> Policy:
        """The teacher acting over the actor's own action labels, when it can (a DVL can).

        A goal-frame actor imitates a DVL whose headings are laid out from the goal too,
        so every demonstrated action is exactly one of the actor's labels and the teacher's
        action values score those labels.
        """
        teacher = self.teacher
        assert teacher is not None, "checked when the trainer was built"
        if isinstance(teacher, ActionValuePolicy):
            return teacher.in_frame("goal" if self.ac.frame == "robot_centric" else "world")
        if self.ac.il_regret_coef > 0:
            raise CrowdplanError(
                f"a2cmp.il_regret_coef={self.ac.il_regret_coef} needs a teacher with action values (a DVL); "
                "pass a DVL teacher or set a2cmp.il_regret_coef=0"
            )
        return teacher

    # -- phases ------------------------------------------------------------------------------
    def imitation(self) -> None:
        """Algorithm 3 lines 1-3: collect D (line 1); imitate it (line 2); theta <- theta' (line 3)."""
        cfg, teacher, n = self.cfg, self.teacher_view(), self.ac.il_episodes
        seed = stream_seed(cfg.seed, "dvl_demos")
        bar = progress_bar(n, 0, "a2cmp demonstrations (DVL)", self.progress)
        recs = collect_demonstrations(cfg, teacher, n, seed, self.rng, bar=bar, workers=self.workers)
        bar.close()
        # Labels come from the teacher's velocities, expressed in the actor's action frame.
        regret = self.ac.il_regret_coef > 0  # teacher_view() made sure the teacher has action values then
        q = teacher.action_values if regret and isinstance(teacher, ActionValuePolicy) else None
        actor = A2CMPPolicy(self.learner, self.actions, self.ac.frame)  # imitation runs in one world, unwrapped
        data = demonstration_arrays(recs, self._encode, cfg, label=actor.labels, action_values=q)
        hist = imitate_actor_critic(
            self.learner,
            data,
            self.ac.il_epochs,
            self.ac.il_lr,
            self.ac.batch_size,
            self.ac.critic_coef,
            self.rng,
            regret_coef=self.ac.il_regret_coef,
        )
        self.behaviour.load_state_dict(self.learner.state_dict())
        succ = sum(r.outcome.name == "SUCCESS" for r in recs)
        self.il_summary = {
            "demonstrations": len(recs),
            **({"timeouts_only": True} if only_timeouts(recs) else {}),
            "teacher_success_of_qualified": succ / len(recs),
            "samples": len(data["state"]),
            **(hist[-1] if hist else {}),
        }
        self.stage = "rl"
        self._save("last")

    def act(self, count: int = 1) -> list[EpisodeRecord]:
        """Algorithm 3 lines 6-11: episodes ``episode..`` of theta sampling from pi, ``count`` side by side
        (``a2cmp.act_batch``: theta is fixed until a sync, so it is the same method at far less cost)."""
        policy = self.policy("sample", self.behaviour)
        if self.mixture is not None:  # each episode in its suite cell
            return self.mixture.run(policy, self.episode, count, self.stream, self.rng)
        cases = [Case("train", self.episode + i, self.stream) for i in range(count)]
        return run_episodes(self.cfg, policy, cases, self.rng, count)

    def store(self, rec: EpisodeRecord) -> None:
        """Algorithm 3 lines 12-13: only a qualified episode enters E, with Eq. 19 targets from theta'_v now.

        ``a2cmp.store_timeouts`` keeps timed-out episodes too: a timeout truncates the
        episode, so its last target bootstraps from the value of the state it stopped in.
        """
        timeout = rec.outcome == Outcome.TIMEOUT
        if not (qualified(rec) or (timeout and self.ac.store_timeouts)):
            return
        tr = self._transitions(rec)
        mu = rec.extras["action_probs"][np.arange(rec.steps), rec.action_index]
        steps = len(tr["state"])
        if not steps:
            return
        with torch.no_grad():
            _, v_next = self.learner(torch.from_numpy(tr["next_state"]))
        target = lambda_returns(tr["reward"], v_next.numpy(), tr["done"], tr["discount"], self.ac.td_lambda)
        # mu(a|s): the probability the acting network gave each action (for the ratio loss).
        self.memory.push(
            state=tr["state"],
            action=tr["action"],
            target=target.astype(np.float32),
            behaviour_prob=mu[:steps].astype(np.float32),
        )

    def _transitions(self, rec: EpisodeRecord) -> dict[str, np.ndarray]:
        """The episode's transitions in the states the network read (through MapAware: its views)."""
        if not self.ac.map_aware:
            return transitions(rec, self._encode, self.cfg)
        return seen_transitions(rec, self._encode, self.cfg, self.width)

    def optimise(self) -> dict[str, float]:
        """Lines 16-26: N minibatches of L, Eqs. 21-26.

        ``a2cmp.update_per = "experience"`` follows lines 17-25 literally: the networks are
        updated once per experience i of the minibatch (L steps per minibatch), each
        advantage normalised with the minibatch's statistics taken before the first step.
        ``"minibatch"`` takes one step on the minibatch's mean loss.
        """
        out: dict[str, float] = {}
        if len(self.memory) == 0:
            return out
        ratio = self.ac.policy_loss == "ratio"
        fast = self.ac.update_per == "experience" and supported(self.learner, self.optimizer)
        for _ in range(self.ac.minibatches_per_episode):
            sample = self.memory.sample(self.rng, self.ac.batch_size)
            if fast:  # the same steps in numpy (crowdplan.training.experience_updates)
                out = update_per_experience(self.learner, self.optimizer, sample, self.ac)
                continue
            b = {k: torch.from_numpy(v) for k, v in sample.items()}
            if self.ac.update_per == "experience":
                with torch.no_grad():
                    adv = b["target"] - self.learner(b["state"])[1]
                stats = (float(adv.mean()), float(adv.std())) if len(adv) > 1 else (0.0, 1.0)
                chunks = [slice(i, i + 1) for i in range(len(adv))]
            else:
                stats, chunks = None, [slice(None)]
            for c in chunks:
                logits, values = self.learner(b["state"][c])
                losses = a2cmp_losses(
                    logits,
                    values,
                    b["action"][c],
                    b["target"][c],
                    self.ac.entropy_coef,
                    self.ac.critic_coef,
                    behaviour_probs=b["behaviour_prob"][c] if ratio else None,
                    ratio_clip=self.ac.ratio_clip,
                    normalize_advantage=self.ac.normalize_advantage,
                    advantage_stats=stats,
                )
                self.optimizer.zero_grad()
                losses["total"].backward()
                self.optimizer.step()
            out = {f"losses/{k}": float(v.item()) for k, v in losses.items()}
        return out

    def rl_episodes(self) -> Iterator[dict]:
        """Algorithm 3 lines 6-26: act (6-11, a batch at once), then each in order store (12-13), learn (16-26)."""
        for rec in self.act(self.batch_length(self.ac.act_batch, self.ac.sync_every_episodes)):
            self.store(rec)
            cell = self.cell_field(self.episode)
            losses = self.optimise()
            check_finite(losses, self.episode + 1, 'lower a2cmp.lr, or set a2cmp.rl_optimizer = "adam"')
            self.episode += 1
            yield episode_metrics(rec, self.episode, self.cfg, **cell, **losses)

    def sync(self) -> None:
        """Algorithm 3 line 27, every ``a2cmp.sync_every_episodes`` episodes: theta <- theta'."""
        if self.episode % self.ac.sync_every_episodes == 0:
            self.behaviour.load_state_dict(self.learner.state_dict())

    def greedy_policy(self) -> Policy:
        return self.policy("greedy")

    # -- checkpoints (crowdplan.training.a2cmp_state) -------------------------------------------
    def _save(self, which: str) -> None:
        save_state(self, which)

    def _load(self, path: Path) -> None:
        load_state(self, path)
