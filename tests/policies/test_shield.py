import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.config import OrcaConfig
from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.base import Observation
from crowdplan.policies.map_aware import MapAware
from crowdplan.policies.networks import build_network
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.policies.shield import HORIZON_STEPS, Shielded
from crowdplan.sim.geometry import min_separation
from crowdplan.sim.obstacles import segments_of, sweep_distance


class Preferring(A2CMPPolicy):
    """An A2CMP policy whose action probabilities are given: the shield's choices can be predicted."""

    def __init__(self, probs: np.ndarray) -> None:
        torch.manual_seed(0)
        super().__init__(build_network("attention", 0, 81, (16, 16)), ActionSet())
        self.probs = probs

    def distribution(self, obs):
        return np.tile(self.probs, (obs.batch_size, 1)), np.zeros(obs.batch_size)


def _robot(pos, goal):
    r = np.zeros((1, T.ROBOT_DIM))
    r[0, [T.R_PX, T.R_PY]], r[0, [T.R_GX, T.R_GY]] = pos, goal
    r[0, [T.R_RADIUS, T.R_VPREF]] = [0.3, 1.0]
    return r


def _human(pos, vel, radius=0.3):
    h = np.zeros((1, 1, T.HUMAN_DIM))
    h[0, 0, [T.H_PX, T.H_PY]], h[0, 0, [T.H_VX, T.H_VY]], h[0, 0, T.H_RADIUS] = pos, vel, radius
    return h


def _ranked(first: list[int]) -> np.ndarray:
    """Probabilities that rank ``first`` ahead of the rest, in that order."""
    p = np.full(81, 1e-4)
    for rank, k in enumerate(first):
        p[k] = 1.0 - 0.1 * rank
    return p / p.sum()


def _fastest_toward_goal(policy, obs) -> int:
    vel = np.array([policy.index_velocity(np.array([k]), obs.robot)[0] for k in range(81)])
    goal = obs.robot[0, [T.R_GX, T.R_GY]] - obs.robot[0, [T.R_PX, T.R_PY]]
    return int(np.argmax(vel @ (goal / np.linalg.norm(goal))))


def test_a_safe_choice_is_left_as_it_is():
    obs = Observation(_robot([-4.0, 0.0], [4.0, 0.0]), _human([0.0, 3.0], [0.0, 0.0]), 0.25)
    inner = Preferring(_ranked([3, 7]))
    a = inner.act(obs, np.random.default_rng(0))
    b = Shielded(inner).act(obs, np.random.default_rng(0))
    np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(a.action_index, b.action_index)
    assert not b.extras["shielded"].any()


def test_an_action_into_a_wall_is_replaced_by_the_most_probable_one_that_clears_it():
    wall = np.array([[0.4, -2.0], [0.4, 2.0]])  # 0.1 m in front of the robot's surface
    obs = Observation(_robot([0.0, 0.0], [3.0, 0.0]), np.zeros((1, 0, T.HUMAN_DIM)), 0.25, obstacle_shapes=((wall,),))
    probe = Preferring(_ranked([]))
    ahead = _fastest_toward_goal(probe, obs)
    vel = np.array([probe.index_velocity(np.array([k]), obs.robot)[0] for k in range(81)])
    wall_gap = sweep_distance(np.zeros((81, 2)), vel * 0.25, segments_of((wall,))).min(axis=1) - 0.3
    safe = np.flatnonzero(wall_gap >= 0)
    unsafe = np.flatnonzero(wall_gap < 0)
    assert ahead in unsafe and len(safe)
    order = [ahead, *unsafe[:3].tolist(), int(safe[-1]), int(safe[0])]  # two safe actions, the later one preferred
    out = Shielded(Preferring(_ranked(order))).act(obs, np.random.default_rng(0))
    assert out.action_index[0] == safe[-1] and out.extras["shielded"][0]
    np.testing.assert_allclose(out.velocities[0], vel[safe[-1]])


def test_a_human_walking_into_the_robot_is_avoided_and_when_nothing_is_safe_the_largest_gap_wins():
    obs = Observation(_robot([0.0, 0.0], [4.0, 0.0]), _human([1.0, 0.0], [-1.0, 0.0]), 0.25)
    probe = Preferring(_ranked([]))
    ahead = _fastest_toward_goal(probe, obs)
    out = Shielded(Preferring(_ranked([ahead]))).act(obs, np.random.default_rng(0))
    assert out.extras["shielded"][0] and out.action_index[0] != ahead
    h = obs.humans[0]
    gap = min_separation(obs.robot[0, :2], out.velocities[0], 0.3, h[:, :2], h[:, 2:4], h[:, 4], 0.25)
    assert gap.min() >= 0.0
    # A human overlapping the robot already: no action is safe, so the one that gains the most room is taken.
    trapped = Observation(_robot([0.0, 0.0], [4.0, 0.0]), _human([0.5, 0.0], [0.0, 0.0]), 0.25)
    shield = Shielded(Preferring(_ranked([ahead])))
    out = shield.act(trapped, np.random.default_rng(0))
    vel = np.array([probe.index_velocity(np.array([k]), trapped.robot)[0] for k in range(81)])
    gaps = np.minimum(*shield.gaps_apart(trapped, vel[None]))[0]
    assert (gaps < 0).all() and out.action_index[0] == int(np.argmax(gaps))


def test_padding_rows_are_no_one():
    humans = _human([0.5, 0.0], [0.0, 0.0], radius=-1.0)  # a padded row right on the robot
    obs = Observation(_robot([0.0, 0.0], [4.0, 0.0]), humans, 0.25)
    out = Shielded(Preferring(_ranked([5]))).act(obs, np.random.default_rng(0))
    assert out.action_index[0] == 5 and not out.extras["shielded"].any()


def test_it_wraps_map_aware_policies_and_refuses_ones_that_do_not_rank_their_actions():
    wall = np.array([[0.4, -2.0], [0.4, 2.0]])
    obs = Observation(_robot([0.0, 0.0], [3.0, 0.0]), np.zeros((1, 0, T.HUMAN_DIM)), 0.25, obstacle_shapes=((wall,),))
    out = Shielded(MapAware(Preferring(_ranked([]))))
    assert out.name == "a2cmp"
    chosen = out.act(obs, np.random.default_rng(0))
    assert min(g[0, 0] for g in out.gaps_apart(obs, chosen.velocities[:, None])) >= 0.0
    with pytest.raises(CrowdplanError, match="--shield needs a policy that ranks its actions") as err:
        Shielded(OrcaPolicy(OrcaConfig()))
    assert "\n" not in str(err.value)


def test_when_nothing_is_safe_the_walls_come_first():
    # A human walking up from behind at 1 m/s and a wall 0.05 m ahead: the actions that outrun the human
    # run into the wall, and every other one lets the human reach the robot. The shield keeps off the wall.
    wall = np.array([[0.35, -2.0], [0.35, 2.0]])
    obs = Observation(_robot([0.0, 0.0], [3.0, 0.0]), _human([-0.7, 0.0], [1.0, 0.0]), 0.25, obstacle_shapes=((wall,),))
    probe = Preferring(_ranked([]))
    vel = np.array([probe.index_velocity(np.array([k]), obs.robot)[0] for k in range(81)])
    shield = Shielded(Preferring(_ranked([_fastest_toward_goal(probe, obs)])))
    human, walls = shield.gaps_apart(obs, vel[None])
    assert not ((human >= 0) & (walls >= 0)).any()  # nothing is safe
    assert walls[0, int(np.argmax(human[0]))] < 0  # the most room from the human is in the wall
    out = shield.act(obs, np.random.default_rng(0))
    k = out.action_index[0]
    assert out.extras["shielded"][0] and walls[0, k] >= 0 and human[0, k] == human[0][walls[0] >= 0].max()


def test_a_batch_decides_each_row_as_it_would_alone():
    # Row 0 is safe as chosen, row 1 heads into a human, row 2 into a wall: only rows 1 and 2 are re-scored,
    # and every row's decision equals that of the row alone.
    wall = np.array([[0.4, -2.0], [0.4, 2.0]])
    far = (np.array([[10.0, 10.0], [11.0, 10.0]]),)
    robots = np.concatenate([_robot([-4.0, 0.0], [4.0, 0.0]), _robot([0.0, 0.0], [4.0, 0.0]), _robot([0, 0], [3, 0])])
    humans = np.concatenate([_human([0, 3], [0, 0]), _human([1.0, 0.0], [-1.0, 0.0]), _human([0, -5], [0, 0])])
    obs = Observation(robots, humans, 0.25, obstacle_shapes=(far, far, (wall,)))
    probe = Preferring(_ranked([]))
    shield = Shielded(Preferring(_ranked([_fastest_toward_goal(probe, obs.select(np.array([1]))), 3, 7])))
    out = shield.act(obs, np.random.default_rng(0))
    assert out.extras["shielded"].tolist() == [False, True, True]
    for i in range(3):
        alone = shield.act(obs.select(np.array([i])), np.random.default_rng(0))
        assert out.action_index[i] == alone.action_index[0]
        np.testing.assert_array_equal(out.velocities[i], alone.velocities[0])


def test_a_human_crossing_fast_is_avoided_over_the_horizon_not_only_the_next_step():
    # A human 1.5 m to the side of the robot's path, crossing it at 2 m/s: driving on at full speed clears
    # the next step but meets the human within the second. A one-step shield lets it through; the
    # default shield (HORIZON_STEPS) does not, and takes an action that keeps clear for the whole horizon.
    obs = Observation(_robot([0.0, 0.0], [4.0, 0.0]), _human([0.75, -1.5], [0.0, 2.0]), 0.25)
    probe = Preferring(_ranked([]))
    ahead = _fastest_toward_goal(probe, obs)
    vel = np.array([probe.index_velocity(np.array([k]), obs.robot)[0] for k in range(81)])
    h = obs.humans[0]
    soon = [
        min_separation(obs.robot[0, :2], vel[ahead], 0.3, h[:, :2], h[:, 2:4], h[:, 4], t).min() for t in (0.25, 1.0)
    ]
    assert soon[0] >= 0.0 > soon[1]
    one = Shielded(Preferring(_ranked([ahead])), horizon_steps=1).act(obs, np.random.default_rng(0))
    assert one.action_index[0] == ahead and not one.extras["shielded"][0]
    out = Shielded(Preferring(_ranked([ahead]))).act(obs, np.random.default_rng(0))
    assert out.extras["shielded"][0] and out.action_index[0] != ahead
    held = min_separation(obs.robot[0, :2], out.velocities[0], 0.3, h[:, :2], h[:, 2:4], h[:, 4], HORIZON_STEPS * 0.25)
    assert held.min() >= 0.0
    with pytest.raises(CrowdplanError, match="at least one step"):
        Shielded(Preferring(_ranked([])), horizon_steps=0)


def test_a_value_policy_is_shielded_by_its_action_values():
    """DVL and SARL rank actions by value: an unsafe choice gives way to the highest-valued safe action."""
    from crowdplan.config import Config
    from crowdplan.policies.registry import make_policy

    policy = make_policy("sarl", Config(), shield=True)
    wall = np.array([[-1.67, -2.0], [-1.67, 2.0]])  # 0.03 m ahead of the robot's surface, across its way
    far = _human([0.0, 4.0], [0.0, 0.0])  # SARL was trained among 5 humans; with one far away it heads for the goal
    obs = Observation(_robot([-2.0, 0.0], [3.0, 0.0]), far, 0.25, obstacle_shapes=((wall,),))
    plain = policy.inner.act(obs, np.random.default_rng(0))
    out = policy.act(obs, np.random.default_rng(0))
    assert out.extras["shielded"][0]  # SARL never saw walls: it drives at the goal, through this one
    candidates = policy._velocities(obs, np.arange(81)[None], np.zeros(1))
    safe = policy.wall_gaps(obs, candidates)[0] >= 0.0
    assert not safe[plain.action_index[0]] and safe[out.action_index[0]]
    values = plain.extras["action_values"][0]
    assert values[out.action_index[0]] == values[safe].max()
