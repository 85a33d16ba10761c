"""Deep V-learning, Algorithm 1, with CrowdNav's CADRL schedule.

Where each line of Algorithm 1 runs (the episode loop itself, lines 4 and 14,
is :meth:`TrainingLoop.reinforcement_learning`):

- lines 1-3, :meth:`DVLTrainer.imitation`: V regressed on the discounted returns
  of ORCA demonstrations D; V_target <- V; E <- D.
- lines 5-7, :meth:`DVLTrainer.act`: one episode of epsilon-greedy lookahead.
- line 8, :meth:`DVLTrainer.store`: the episode's transitions into E, only when it
  ends at the goal or in a collision (as in CrowdNav).
- lines 9-11, :meth:`DVLTrainer.optimise`: several minibatches per episode (after
  it, not every step: CrowdNav's schedule), each with TD targets from V_target.
- line 13, :meth:`DVLTrainer.sync`: V_target <- V every K episodes (CrowdNav's
  schedule; the paper's line 13 says every episode).

``dvl.init_from`` starts RL from a trained model instead of lines 1-3, and SARL can
act through :class:`~crowdplan.policies.map_aware.MapAware` (``dvl.map_aware``) across
the benchmark's worlds (``dvl.mixture``), as A2CMP's robust recipe does.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.attention_value import pad_value_rows
from crowdplan.policies.base import Policy
from crowdplan.policies.dvl import DVLPolicy
from crowdplan.policies.ensemble_value import EnsembleMLP, member_mean
from crowdplan.policies.exploration import EpsilonGreedy
from crowdplan.policies.features import mirror_features, value_features, value_input_dim
from crowdplan.policies.loading import build_value_net
from crowdplan.policies.map_aware import MapAware
from crowdplan.rollout import Case, EpisodeRecord, run_episodes
from crowdplan.training.common import (
    episode_metrics,
    flushing_denormals,
    qualified,
    setup_threads,
    stream_seed,
    transitions,
)
from crowdplan.training.dvl_state import load_state, save_state
from crowdplan.training.imitation import demonstration_arrays, imitate_value, only_timeouts, orca_demonstrations
from crowdplan.training.loop import TrainingLoop
from crowdplan.training.losses import td_targets
from crowdplan.training.member_worker import MemberWorker, sgd_steps
from crowdplan.training.memory import ReplayMemory
from crowdplan.training.mixture import Mixture, entities, seen_transitions
from crowdplan.training.warm_start import copy_dvl_start, dvl_start
from crowdplan.types import Outcome


def epsilon_at(episode: int, start: float, end: float, decay_episodes: int) -> float:
    """Linear decay from start to end over the first ``decay_episodes`` episodes (0-based episode)."""
    if decay_episodes <= 0 or episode >= decay_episodes:
        return end
    return start + (end - start) * episode / decay_episodes


class DVLTrainer(TrainingLoop):
    """Algorithm 1. Build with a config and a run folder, then call :meth:`train`."""

    def __init__(
        self,
        cfg: Config,
        run_dir: str | Path,
        resume: bool = False,
        overwrite: bool = False,
        progress: bool = True,
        workers: int = 1,
    ) -> None:
        self.cfg, self.dc = cfg, cfg.dvl
        self.workers = workers  # processes for the demonstrations and the ensemble's members; 1: this one
        self.members_worker: MemberWorker | None = None
        self.schedule, self.label = cfg.dvl, "dvl"
        start = dvl_start(cfg) if self.dc.init_from and not resume else None  # checked before any folder
        self.run_dir = self.open_run_dir(run_dir, cfg, "dvl", resume, overwrite)
        self.progress = progress
        setup_threads(cfg.seed)
        self.actions = ActionSet(cfg.actions, cfg.sim)
        self.mixture = Mixture(cfg) if self.dc.mixture == "suite" else None
        self.width = d = value_input_dim(entities(cfg, self.mixture, self.dc.map_aware))  # stored states' width
        self.model = build_value_net(self.dc, d, np.random.default_rng(np.random.SeedSequence([cfg.seed, 12])))
        self.target = build_value_net(self.dc, d, np.random.default_rng(0))
        self.target.copy_from(self.model)
        self.next_values: np.ndarray | None = None  # V_target(s') per memory slot; see _next_values_at
        self.memory = ReplayMemory(
            self.dc.memory_capacity,
            {
                "state": ((d,), "float32"),
                "next_state": ((d,), "float32"),
                "action": ((), "int64"),
                "reward": ((), "float32"),
                "done": ((), "float32"),
                "discount": ((), "float32"),
            },
        )
        self.rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 11]))
        self.stage, self.episode, self.best = "il", 0, None
        self.il_summary = None
        self.elapsed_s = 0.0
        self.note_missing_checkpoint(resume)
        if resume and (self.run_dir / "checkpoints" / "last.safetensors").is_file():
            self._load(self.run_dir / "checkpoints" / "last.safetensors")
        elif self.dc.init_from:
            self.il_summary = copy_dvl_start(start or dvl_start(cfg), self.model, self.target, self.dc.init_from)
            self.stage = "rl"

    # -- policy views ------------------------------------------------------------------------
    def policy(self, mirror: bool | None = None) -> Policy:
        """The lookahead on the live weights (through MapAware with ``dvl.map_aware``); ``mirror`` defaults
        to acting's setting (``dvl.mirror = "train"``)."""
        dc = self.dc
        inner = DVLPolicy(
            self.model,
            self.actions,
            self.cfg.reward,
            self.cfg.sim,
            dc.heading_feature,
            dc.action_frame,
            dc.slot_order,
            dc.mirrored_training if mirror is None else mirror,
        )
        return MapAware(inner) if dc.map_aware else inner

    def _encode(self, robot, humans):
        return value_features(robot, humans, self.dc.heading_feature)

    # -- phases ------------------------------------------------------------------------------
    def imitation(self) -> None:
        """Algorithm 1 lines 1-3: V from demonstrations D (line 1); E <- D (line 3); V_target <- V (line 2)."""
        cfg = self.cfg
        recs = orca_demonstrations(self.cfg, self.rng, self.progress, self.workers)
        data = demonstration_arrays(recs, self._encode, cfg)
        losses = imitate_value(
            self.model, data, self.dc.il_epochs, self.dc.il_lr, self.dc.momentum, self.dc.batch_size, self.rng
        )
        for r in recs:
            self.memory.push(**transitions(r, self._encode, cfg))
        self.target.copy_from(self.model)
        self.next_values = None
        self.il_summary = {
            "demonstrations": len(recs),
            **({"timeouts_only": True} if only_timeouts(recs) else {}),
            "samples": len(data["state"]),
            "final_mse": losses[-1] if losses else None,
        }
        self.stage = "rl"
        self._save("last")

    def act(self, epsilon: float) -> EpisodeRecord:
        """Algorithm 1 lines 5-7: one training episode, each step the lookahead's argmax or, with
        probability ``epsilon``, a random action."""
        explorer = EpsilonGreedy(self.policy(), self.actions, epsilon)  # type: ignore[arg-type]  # MapAware too
        stream = stream_seed(self.cfg.seed, "dvl_rl")
        if self.mixture is not None:  # the episode in its suite cell
            return self.mixture.run(explorer, self.episode, 1, stream, self.rng)[0]
        (rec,) = run_episodes(self.cfg, explorer, [Case("train", self.episode, stream)], self.rng)
        return rec

    def store(self, rec: EpisodeRecord) -> None:
        """Algorithm 1 line 8: every step into E, exploratory ones too, if the episode qualified (or timed out,
        with ``dvl.store_timeouts``: a truncation, its last target bootstrapped). Through MapAware: the views."""
        if not (qualified(rec) or (self.dc.store_timeouts and rec.outcome == Outcome.TIMEOUT)):
            return
        if self.dc.map_aware:
            self._push(**seen_transitions(rec, self._encode, self.cfg, self.width, pad_value_rows))
        else:
            self._push(**transitions(rec, self._encode, self.cfg))

    def optimise(self, n_batches: int) -> float:
        """Minibatch TD regression toward r + gamma V_target(s') (Algorithm 1 lines 9-11).

        With ``workers > 1`` the ensemble's last members step in a second process meanwhile
        (:mod:`crowdplan.training.member_worker`): the same steps, so the same weights.
        """
        if len(self.memory) == 0:
            return float("nan")
        lr, mom = self.dc.rl_lr, self.dc.momentum
        worker = self._member_worker()
        if worker is None or n_batches == 0:
            total = 0.0
            for _ in range(n_batches):
                x, y = self._minibatch()
                with flushing_denormals():  # the momentum of dead units; forward passes run without
                    total += self.model.sgd_mse_step(x, y, lr, mom)
            return total / max(n_batches, 1)
        # The draws do not depend on the weights, so drawing them all first changes nothing.
        batches = [self._minibatch() for _ in range(n_batches)]
        xs, ys, f = np.stack([b[0] for b in batches]), np.stack([b[1] for b in batches]), worker.first
        assert isinstance(self.model, EnsembleMLP), "_member_worker splits only ensembles"
        view = self.model.members_view(0, f)  # before start: it makes the momentum buffers
        job = worker.start(self.model, xs[:, f:], ys[:, f:], lr, mom)
        first = sgd_steps(view, xs[:, :f], ys[:, :f], lr, mom)
        rest = worker.finish(self.model, job)
        total = 0.0
        for a, b in zip(first, rest, strict=True):
            total += member_mean(a + b, self.dc.batch_size)
        return total / max(n_batches, 1)

    def _minibatch(self) -> tuple[np.ndarray, np.ndarray]:
        """One minibatch per ensemble member, each against its own target member: rows (K, B, d), targets (K, B)."""
        k, size = self.model.members, self.dc.batch_size
        slots = self.memory.sample_slots(self.rng, k * size)
        b = self.memory.take(slots, ("state", "reward", "done", "discount"))
        v_next = self._next_values_at(slots.reshape(k, size))
        if k == 1:
            v_next = v_next[0]
        else:
            b = {key: v.reshape(k, size, *v.shape[1:]) for key, v in b.items()}
        y = td_targets(b["reward"], v_next, b["done"], b["discount"])
        if self.dc.mirrored_training:  # a state and its mirror image share their target
            flip = self.rng.random(b["state"].shape[:-1]) < 0.5
            b["state"] = np.where(flip[..., None], mirror_features(b["state"]), b["state"])
        return b["state"], y

    def _member_worker(self) -> MemberWorker | None:
        """The process stepping the ensemble's last members, when ``workers > 1`` and there are members to split."""
        splittable = isinstance(self.model, EnsembleMLP) and self.model.members > 1
        if self.members_worker is None and self.workers > 1 and splittable:
            # The first half (rounded up) here: measured faster than the other way round (docs/speed.md).
            self.members_worker = MemberWorker(first=(self.model.members + 1) // 2)
        return self.members_worker

    def release(self) -> None:
        """Give up the run folder's lock and end the members' process."""
        if self.members_worker is not None:
            self.members_worker.close()
            self.members_worker = None
        super().release()

    def _next_values_at(self, slots: np.ndarray) -> np.ndarray:
        """V_target(s') of the memory rows ``slots`` (K, B) for member k's row k: (K, B).

        Why a cache: the target network changes only at a sync (every K episodes), so
        each stored s' needs V_target(s') once per sync, not once per time it is sampled
        (about 30 times at 100 minibatches of 100 per episode). Values are computed for
        the whole memory at the first minibatch after a sync and for new rows as they are
        pushed (:meth:`_push`); the numbers are Algorithm 1's, at about 10% less time per episode.
        """
        if self.next_values is None:
            k = self.model.members
            self.next_values = np.zeros((k, self.memory.capacity), dtype=np.float32)
            self._fill_next_values(self.next_values, np.arange(len(self.memory)))
        return self.next_values[np.arange(slots.shape[0])[:, None], slots]

    def _fill_next_values(self, into: np.ndarray, slots: np.ndarray, chunk: int = 4096) -> None:
        value = self.target.member_values
        for i in range(0, len(slots), chunk):
            part = slots[i : i + chunk]
            v = self._target_values(self.memory.take(part, ("next_state",))["next_state"], value)
            into[:, part] = v.reshape(-1, len(part))

    def _target_values(self, next_state: np.ndarray, value) -> np.ndarray:
        """V'(s') of a minibatch, mirror-averaged when acting is (``dvl.mirror = "train"``)."""
        if not self.dc.mirrored_training:
            return value(next_state)
        return 0.5 * (value(next_state) + value(mirror_features(next_state)))

    def _push(self, **rows: np.ndarray) -> None:
        """E <- E + rows, keeping the V_target(s') cache current."""
        slots = self.memory.push(**rows)
        if self.next_values is not None:
            self._fill_next_values(self.next_values, slots)

    def rl_episodes(self) -> Iterator[dict]:
        """Algorithm 1 lines 5-12, one episode: act (lines 5-7), store (line 8), learn (lines 9-11)."""
        dc = self.dc
        eps = epsilon_at(self.episode, dc.epsilon_start, dc.epsilon_end, dc.epsilon_decay_episodes)
        rec = self.act(eps)
        self.store(rec)
        cell = self.cell_field(self.episode)
        loss = self.optimise(dc.batches_per_episode)
        self.episode += 1
        yield episode_metrics(rec, self.episode, self.cfg, **cell, **{"train/epsilon": eps, "losses/value": loss})

    def sync(self) -> None:
        """Algorithm 1 line 13, every ``dvl.target_update_episodes`` episodes: V_target <- V."""
        if self.episode % self.dc.target_update_episodes == 0:
            self.target.copy_from(self.model)
            self.next_values = None

    def greedy_policy(self) -> Policy:
        """What validation scores and checkpoints ship (the policy ``load_policy`` rebuilds)."""
        return self.policy(mirror=self.dc.mirrored_decisions)

    # -- checkpoints (crowdplan.training.dvl_state) --------------------------------------------
    def _save(self, which: str) -> None:
        save_state(self, which)

    def _load(self, path: Path) -> None:
        load_state(self, path)
