"""The single env's float step gives exactly what the batched code gives: observations, rewards, flags, infos.

The reference runs each episode in both slots of a two-slot world, so it takes the
world's batched path and the env functions the vector env uses (``advance``,
``encode``), and is compared bit for bit over long random-action runs.
"""

import math

import numpy as np
import pytest
from gymnasium.utils import seeding

from crowdplan.envs.crowd_env import CrowdNavEnv, advance, draw_episode
from crowdplan.envs.observation import encode, select
from crowdplan.envs.rewards import TERMS, one_step_terms, reward_terms, total_reward
from crowdplan.sim import CrowdWorld
from crowdplan.types import Outcome

SETTINGS = {
    "default": ([], "flat"),
    "structured": ([], "structured"),
    "progress_shaping": (["reward.shaping=progress"], "flat"),
    "cadrl_square_10": (["reward.discomfort_form=cadrl", "sim.scenario=square_crossing", "sim.n_humans=10"], "flat"),
    "no_discomfort_invisible": (["reward.discomfort_form=none", "sim.robot_visible=false"], "flat"),
    "unicycle": (["sim.kinematics=unicycle"], "structured"),
    "constant_velocity": (["sim.human_policy=constant_velocity"], "flat"),
    "no_humans": (["sim.n_humans=0"], "flat"),
    "corridor": (["world.scene=corridor", "world.observed_obstacles=3", "sim.n_humans=3"], "structured"),
    "room_mix": (
        ["world.scene=room", 'world.human_models=["social_force", "standing"]', "world.model_shares=[0.5, 0.5]"],
        "flat",
    ),
}


def same_obs(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_obs(a[k], b[k]) for k in a)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


class Reference:
    """The env's episodes through the batched world path: each episode in both slots of a two-slot world."""

    def __init__(self, env: CrowdNavEnv, seed: int) -> None:
        self.env, self.rng = env, seeding.np_random(seed)[0]  # the generator env.reset(seed=seed) makes
        self.world = CrowdWorld(env.cfg.sim, env.cfg.orca, 2, env.cfg.world)

    def reset(self):
        spec = draw_episode(self.rng, self.env.cfg, self.env.phase)
        self.world.reset(0, spec)
        self.world.reset(1, spec)
        return self.observe()

    def observe(self):
        return select(encode(self.world.state, self.env.observation, self.env._n_obstacles), 0)

    def step(self, action: int):
        events, terms, reward, outcome = advance(self.world, self.env.actions, self.env.cfg, np.array([action] * 2))
        info = {
            "outcome": Outcome(int(outcome[0])),
            "reward_terms": {k: float(v[0]) for k, v in terms.items()},
            "min_separation_m": float(events.min_separation_m[0]),
            "time_s": float(self.world.state.time_s[0]),
        }
        ended = bool(events.collision[0] or events.reached_goal[0])
        return self.observe(), float(reward[0]), ended, bool(events.timeout[0]), info


@pytest.mark.parametrize("setting", sorted(SETTINGS))
def test_random_action_runs_match_the_batched_reference_bit_for_bit(setting):
    overrides, observation = SETTINGS[setting]
    env = CrowdNavEnv(overrides=overrides, observation=observation)
    ref = Reference(env, seed=3)
    actions = np.random.default_rng(11).integers(0, env.actions.n, 1200).tolist()
    obs, _ = env.reset(seed=3)
    assert same_obs(obs, ref.reset())
    ends = {o: 0 for o in Outcome}
    for t, a in enumerate(actions):
        obs, reward, terminated, truncated, info = env.step(a)
        r_obs, r_reward, r_terminated, r_truncated, r_info = ref.step(a)
        assert same_obs(obs, r_obs), f"observation differs at step {t}"
        assert type(reward) is float and reward.hex() == r_reward.hex(), f"reward differs at step {t}"
        assert (terminated, truncated) == (r_terminated, r_truncated)
        assert info == r_info and list(info["reward_terms"]) == list(TERMS)
        assert all(type(v) is float for v in info["reward_terms"].values())
        if terminated or truncated:
            ends[info["outcome"]] += 1
            obs, _ = env.reset()
            assert same_obs(obs, ref.reset())
    assert sum(ends.values()) >= 5  # many episodes, so resets and episode ends are compared too


@pytest.mark.parametrize("form", ["crowdnav", "cadrl", "none"])
def test_one_step_terms_are_the_batched_terms_as_floats(form):
    from crowdplan.config import RewardConfig

    cfg = RewardConfig(discomfort_form=form, collision=-1.0, timeout=-0.5)
    for d in (-0.3, 0.0, 0.05, 0.1999999, 0.2, 0.7, math.inf):
        for collision in (False, True):
            for reached in (False, True):
                for timeout in (False, True):
                    arrays = reward_terms(cfg, np.array([d]), [collision], [reached], [timeout], 0.2, 0.25)
                    floats = one_step_terms(cfg, d, collision, reached, timeout, 0.2, 0.25)
                    assert floats == {k: float(v[0]) for k, v in arrays.items()}
                    assert float(total_reward(arrays)[0]) == total_reward(floats)
