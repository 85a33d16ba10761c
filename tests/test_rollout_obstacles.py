"""The episode loop hands policies the obstacle rows of obstacle scenes, and nothing new in open ones."""

import numpy as np

from crowdplan.config import load_config
from crowdplan.policies.base import Observation, PolicyOutput
from crowdplan.rollout import cases_for, run_episodes


class Recorder:
    """Stands still and keeps every observation."""

    name = "recorder"

    def __init__(self):
        self.seen: list[Observation] = []

    def act(self, obs, rng):
        self.seen.append(obs)
        return PolicyOutput(np.zeros((obs.batch_size, 2)), np.full(obs.batch_size, -1))


def test_policies_get_the_nearest_edges_in_obstacle_scenes_only():
    room = load_config(
        overrides=["sim.n_humans=2", "sim.time_limit_s=1.0", "world.scene=room", "world.observed_obstacles=5"]
    )
    policy = Recorder()
    run_episodes(room, policy, cases_for("test", 3), np.random.default_rng(0), batch_size=2)
    obs = policy.seen[0]
    assert obs.obstacles.shape == (2, 5, 5)
    # The test robot starts at (-4, 0): the room's west wall (x = -5) is its nearest edge, 1 m away.
    np.testing.assert_allclose(obs.obstacles[0, 0, :2], [-5.0, 0.0])
    assert obs.select(np.array([1])).obstacles.shape == (1, 5, 5)
    plain = load_config(overrides=["sim.n_humans=2", "sim.time_limit_s=1.0"])
    policy = Recorder()
    run_episodes(plain, policy, cases_for("test", 1), np.random.default_rng(0))
    assert policy.seen[0].obstacles is None
