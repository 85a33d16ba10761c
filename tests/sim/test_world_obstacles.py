"""The world among static obstacles: robot collisions by sweep, and each human model's treatment of walls."""

import numpy as np
import pytest

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig
from crowdplan.config.world import HUMAN_MODELS
from crowdplan.sim import CrowdWorld, EpisodeSpec
from crowdplan.sim.obstacles import box, clearance, segments_of

WALL = np.array([[0.0, -1.0], [0.0, 1.0]])
OBSTACLE_WORLD = WorldConfig(scene="corridor")  # any non-default world takes the obstacle-aware path


def spec_with(robot_pos, robot_goal, obstacles, human_pos=(), human_goal=(), models=(), routes=(), v_pref=1.0):
    human_pos = np.asarray(human_pos, dtype=float).reshape(-1, 2)
    n = len(human_pos)
    return EpisodeSpec(
        robot_pos=np.asarray(robot_pos, dtype=float),
        robot_goal=np.asarray(robot_goal, dtype=float),
        robot_radius_m=0.3,
        robot_v_pref=v_pref,
        robot_theta=0.0,
        human_pos=human_pos,
        human_goal=np.asarray(human_goal, dtype=float).reshape(-1, 2),
        human_radius_m=np.full(n, 0.3),
        human_v_pref=np.full(n, 1.0),
        obstacles=tuple(obstacles),
        human_model=np.array([HUMAN_MODELS.index(m) for m in models], dtype=int) if n else None,
        human_waypoints=tuple(np.asarray(r, dtype=float) for r in routes),
    )


@pytest.mark.parametrize("batch_size", [1, 2])  # the one-slot path and the batched path
def test_fast_crossing_of_a_thin_wall_is_a_collision(batch_size):
    # At 4 m/s the robot moves 1 m a step: from 0.5 m left of the wall to 0.5 m right of it, both ends clear.
    spec = spec_with([-0.5, 0.0], [5.0, 0.0], [WALL], v_pref=4.0)
    world = CrowdWorld(SimConfig(n_humans=0), OrcaConfig(), batch_size, OBSTACLE_WORLD)
    for b in range(batch_size):
        world.reset(b, spec)
    events = world.step(np.tile([4.0, 0.0], (batch_size, 1)))
    np.testing.assert_allclose(world.state.robot_pos[:, 0], 0.5)
    assert events.collision.all() and world.done.all()
    np.testing.assert_allclose(events.obstacle_gap_m, -0.3)


@pytest.mark.parametrize("batch_size", [1, 2])
def test_passing_a_wall_end_is_no_collision(batch_size):
    spec = spec_with([-0.5, 1.5], [5.0, 1.5], [WALL], v_pref=4.0)  # 0.5 m above the wall's end
    world = CrowdWorld(SimConfig(n_humans=0), OrcaConfig(), batch_size, OBSTACLE_WORLD)
    for b in range(batch_size):
        world.reset(b, spec)
    events = world.step(np.tile([4.0, 0.0], (batch_size, 1)))
    assert not events.collision.any()
    np.testing.assert_allclose(events.obstacle_gap_m, 0.2)


def test_a_paper_world_refuses_an_obstacle_episode():
    with pytest.raises(ValueError, match="world_cfg"):
        CrowdWorld(SimConfig(n_humans=0), OrcaConfig(), 1).reset(0, spec_with([0, 0], [1, 0], [WALL]))


@pytest.mark.parametrize("model", ["orca", "social_force", "constant_velocity"])
def test_every_walking_model_goes_round_a_pillar_to_its_goal_and_never_into_it(model):
    pillar = box(0.0, 0.0, 1.0, 1.0)
    route = [[-0.75, 0.85], [0.75, 0.85], [3.0, 0.0]]  # round the pillar's top
    spec = spec_with([-6.0, 6.0], [-6.0, 7.0], [pillar], [[-3.0, 0.0]], [[3.0, 0.0]], [model], [route])
    world = CrowdWorld(SimConfig(n_humans=1), OrcaConfig(), 1, OBSTACLE_WORLD)
    world.reset(0, spec)
    segs = segments_of([pillar])
    for _ in range(40):
        world.step(np.zeros((1, 2)))
        pos = world.state.human_pos[0]
        assert clearance(pos, [pillar], segs)[0] >= 0.3 - 1e-6
    # The social force has inertia (0.5 s relaxation) and may overshoot a little before it settles.
    np.testing.assert_allclose(world.state.human_pos[0, 0], [3.0, 0.0], atol=0.3)


def test_a_human_walking_straight_at_a_wall_stops_outside_it():
    wall = np.array([[0.0, -5.0], [0.0, 5.0]])
    spec = spec_with(
        [-6.0, 6.0], [-6.0, 7.0], [wall], [[-2.0, 0.0]], [[3.0, 0.0]], ["constant_velocity"], [[[3.0, 0.0]]]
    )
    world = CrowdWorld(SimConfig(n_humans=1), OrcaConfig(), 1, OBSTACLE_WORLD)
    world.reset(0, spec)
    for _ in range(20):
        world.step(np.zeros((1, 2)))
    assert -0.3 - 0.3 < world.state.human_pos[0, 0, 0] <= -0.3


def test_standing_and_replaying_humans():
    track = np.array([[1.0, 1.0], [1.25, 1.0], [1.5, 1.0]])
    spec = spec_with(
        [-6.0, 6.0], [-6.0, 7.0], [], [[0.0, 0.0], [1.0, 1.0]], [[0.0, 0.0], [1.5, 1.0]], ["standing", "replay"]
    )
    spec.human_tracks = (np.zeros((0, 2)), track)
    world = CrowdWorld(SimConfig(n_humans=2), OrcaConfig(), 1, OBSTACLE_WORLD)
    world.reset(0, spec)
    for k in range(4):
        world.step(np.zeros((1, 2)))
        np.testing.assert_allclose(world.state.human_pos[0, 0], [0.0, 0.0])
        np.testing.assert_allclose(world.state.human_pos[0, 1], track[min(k + 1, 2)], atol=1e-12)


def test_orca_humans_avoid_a_social_force_human():
    # Head-on: an ORCA human and a social-force human on one line must both give way, never overlap.
    spec = spec_with(
        [-6.0, 6.0], [-6.0, 7.0], [], [[-2.0, 0.0], [2.0, 0.0]], [[2.0, 0.0], [-2.0, 0.0]], ["orca", "social_force"]
    )
    world = CrowdWorld(SimConfig(n_humans=2, robot_visible=False), OrcaConfig(), 1, WorldConfig(scene="room"))
    world.reset(0, spec)
    gaps = []
    for _ in range(30):
        world.step(np.zeros((1, 2)))
        gaps.append(np.linalg.norm(np.diff(world.state.human_pos[0], axis=0)) - 0.6)
    assert min(gaps) > -0.05
