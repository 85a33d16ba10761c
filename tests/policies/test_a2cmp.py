import numpy as np
import torch

from crowdplan.envs.actions import ActionSet
from crowdplan.policies.a2cmp import A2CMPPolicy, sample_categorical
from crowdplan.policies.base import Observation
from crowdplan.policies.networks import ActorCritic


def test_table1_layer_sizes():
    net = ActorCritic(9 + 5 * 5)
    shapes = [tuple(p.shape) for p in net.parameters()]
    assert shapes == [(128, 34), (128,), (256, 128), (256,), (1, 256), (1,), (81, 256), (81,)]


def test_sampling_follows_the_distribution():
    probs = np.tile([0.7, 0.2, 0.1, 0.0], (20000, 1))
    draws = sample_categorical(probs, np.random.default_rng(0))
    freq = np.bincount(draws, minlength=4) / len(draws)
    np.testing.assert_allclose(freq, [0.7, 0.2, 0.1, 0.0], atol=0.015)


def test_greedy_and_sampled_modes_and_velocities():
    torch.manual_seed(0)
    net = ActorCritic(9 + 5)
    rng = np.random.default_rng(0)
    robot = np.array([[-4.0, 0.0, 0.0, 0.0, 0.3, 4.0, 0.0, 1.0, 0.0]] * 3)
    humans = np.array([[[0.0, 0.0, 0.0, 0.0, 0.3]]] * 3)
    obs = Observation(robot, humans, 0.25)
    actions = ActionSet()
    greedy = A2CMPPolicy(net, actions).act(obs, rng)
    assert len(set(greedy.action_index.tolist())) == 1  # same state, same argmax
    np.testing.assert_allclose(greedy.velocities, actions.to_velocity(greedy.action_index, 1.0))
    assert greedy.extras["action_probs"].shape == (3, 81)
    sampled = A2CMPPolicy(net, actions, mode="sample").act(
        Observation(np.repeat(robot, 100, 0), np.repeat(humans, 100, 0), 0.25), rng
    )
    assert len(set(sampled.action_index.tolist())) > 1  # an untrained actor is close to uniform


def test_wrong_crowd_size_is_a_clear_error():
    import pytest

    from crowdplan.errors import CrowdplanError

    policy = A2CMPPolicy(ActorCritic(9 + 5 * 5), ActionSet())
    obs = Observation(np.zeros((1, 9)), np.zeros((1, 3, 5)), 0.25)
    with pytest.raises(CrowdplanError, match="trained with 5 humans but the scene has 3"):
        policy.act(obs, np.random.default_rng(0))


def test_robot_centric_labels_are_relative_to_the_goal_direction():
    net = ActorCritic(9 + 5)
    actions = ActionSet()
    policy = A2CMPPolicy(net, actions, frame="robot_centric")
    # Robot at the origin with its goal straight up (+y): label "heading 0" means "toward the goal".
    robot = np.array([[0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 4.0, 1.0, 0.0]])
    toward_goal = policy.to_world(actions.to_velocity(np.array([1 + 4]), 1.0), robot)
    np.testing.assert_allclose(toward_goal, [[0.0, 1.0]], atol=1e-12)
    # labels() inverts to_world for every action of the set, in both frames.
    for frame in ("robot_centric", "world"):
        pol = A2CMPPolicy(net, actions, frame=frame)
        idx = np.arange(actions.n)
        world = pol.to_world(actions.to_velocity(idx, 1.0), np.repeat(robot, actions.n, 0))
        np.testing.assert_array_equal(pol.labels(world, np.repeat(robot, actions.n, 0)), idx)


def test_frozen_numpy_path_matches_torch():
    torch.manual_seed(1)
    net = ActorCritic(9 + 5 * 2)
    rng = np.random.default_rng(0)
    robot = np.column_stack(
        [rng.normal(size=(7, 4)), np.full(7, 0.3), rng.normal(size=(7, 2)), np.ones(7), np.zeros(7)]
    )
    humans = np.concatenate([rng.normal(size=(7, 2, 4)), np.full((7, 2, 1), 0.3)], axis=-1)
    obs = Observation(robot, humans, 0.25)
    p_torch, v_torch = A2CMPPolicy(net, ActionSet()).distribution(obs)
    p_np, v_np = A2CMPPolicy(net, ActionSet()).freeze().distribution(obs)
    np.testing.assert_allclose(p_np, p_torch, atol=1e-5)
    np.testing.assert_allclose(v_np, v_torch, atol=1e-5)
    # One robot at a time (the deployed case, encoded without numpy) decides as the batch does.
    frozen = A2CMPPolicy(net, ActionSet()).freeze()
    batch = frozen.act(obs, rng)
    for i in range(len(robot)):
        one = frozen.act(Observation(robot[i : i + 1], humans[i : i + 1], 0.25), rng)
        assert one.action_index[0] == batch.action_index[i]
        np.testing.assert_allclose(one.velocities[0], batch.velocities[i], atol=1e-12)
        np.testing.assert_allclose(one.extras["action_probs"][0], batch.extras["action_probs"][i], atol=1e-6)


def test_unicycle_labels_are_relative_to_the_heading():
    from crowdplan.config import SimConfig

    actions = ActionSet(sim_cfg=SimConfig(kinematics="unicycle"))
    policy = A2CMPPolicy(ActorCritic(9 + 5), actions, frame="robot_centric")
    robot = np.array([[0.0, 0.0, 0.0, 0.0, 0.3, 4.0, 0.0, 1.0, 2.0]])  # heading 2 rad, goal along +x
    ahead = policy.to_world(actions.to_velocity(np.array([1 + 7 * 5 + 4, 1 + 8 * 5 + 4]), 1.0), robot.repeat(2, 0))
    headings = np.arctan2(ahead[:, 1], ahead[:, 0])
    np.testing.assert_allclose(headings, 2.0 + np.linspace(-np.pi / 4, np.pi / 4, 16)[[7, 8]])
    idx = np.arange(actions.n)
    world = policy.to_world(actions.to_velocity(idx, 1.0), np.repeat(robot, actions.n, 0))
    np.testing.assert_array_equal(policy.labels(world, np.repeat(robot, actions.n, 0)), idx)
