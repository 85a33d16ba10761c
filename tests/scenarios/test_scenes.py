"""Obstacle scenes and mixed crowds: every drawn episode is valid, impossible requests are one-line errors."""

import dataclasses
import os

import numpy as np
import pytest

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig
from crowdplan.config.world import HUMAN_MODELS
from crowdplan.scenarios import ScenarioError, case_rng, sample_episode
from crowdplan.scenarios.crowd import model_of_each
from crowdplan.sim import CrowdWorld
from crowdplan.sim.obstacles import clearance, segments_of
from crowdplan.sim.routes import clear_path

SIM = SimConfig(n_humans=6)
MIXED = {
    "human_models": ("orca", "social_force", "constant_velocity", "standing"),
    "model_shares": (0.25, 0.25, 0.25, 0.25),
}
WORLDS = {
    "corridor": WorldConfig(scene="corridor"),
    "room": WorldConfig(scene="room", **MIXED),
    "random_obstacles": WorldConfig(scene="random_obstacles", **MIXED, group_size=2),
    "open_varied": WorldConfig(human_v_pref_range=(0.5, 1.5), human_radius_range=(0.2, 0.45), **MIXED),
}


def check_valid(spec, sim=SIM):
    segs = segments_of(spec.obstacles)
    starts = np.concatenate([spec.robot_pos[None], spec.human_pos])
    goals = np.concatenate([spec.robot_goal[None], spec.human_goal])
    radii = np.concatenate([[spec.robot_radius_m], spec.human_radius_m])
    if len(segs):  # nobody starts or ends in or against an obstacle
        assert (clearance(starts, spec.obstacles, segs) >= radii + 0.1 - 1e-9).all()
        assert (clearance(goals, spec.obstacles, segs) >= radii + 0.1 - 1e-9).all()
    for pts in (starts, goals):  # the paper's no-overlap rule
        d = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + np.eye(len(pts)) * 1e9
        assert (d >= radii[:, None] + radii[None] + sim.discomfort_dist_m - 1e-9).all()
    for i, route in enumerate(spec.human_waypoints):  # each human's route is walkable and ends at its goal
        np.testing.assert_allclose(route[-1], spec.human_goal[i])
        legs = np.concatenate([spec.human_pos[i][None], route])
        assert clear_path(legs[:-1], legs[1:], spec.human_radius_m[i], segs).all()


@pytest.mark.parametrize("name", list(WORLDS))
@pytest.mark.parametrize("phase", ["test", "train"])
def test_scenes_are_valid(name, phase):
    for i in range(15):
        spec = sample_episode(case_rng(phase, i), SIM, phase, WORLDS[name])
        check_valid(spec)
        if name != "corridor":
            assert spec.human_model is not None


def test_scenes_hold_their_obstacles_and_cases_are_reproducible():
    corridor = sample_episode(case_rng("test", 3), SIM, "test", WORLDS["corridor"])
    assert len(corridor.obstacles) == 6  # four walls round the corridor and the doorway's two halves
    room = sample_episode(case_rng("test", 3), SIM, "test", WORLDS["room"])
    assert len(room.obstacles) == 4 + 4 + 1  # walls, pillars, table
    a = sample_episode(case_rng("test", 3), SIM, "test", WORLDS["random_obstacles"])
    b = sample_episode(case_rng("test", 3), SIM, "test", WORLDS["random_obstacles"])
    c = sample_episode(case_rng("test", 4), SIM, "test", WORLDS["random_obstacles"])
    assert len(a.obstacles) == 4
    for u, v in zip(a.obstacles, b.obstacles, strict=True):
        np.testing.assert_array_equal(u, v)
    assert not np.array_equal(a.obstacles[0], c.obstacles[0])
    np.testing.assert_array_equal(a.human_pos, b.human_pos)


def test_the_default_world_draws_the_papers_episodes_bit_identically():
    for i in range(5):
        plain = sample_episode(case_rng("test", i), SIM, "test")
        world = sample_episode(case_rng("test", i), SIM, "test", WorldConfig())
        np.testing.assert_array_equal(plain.human_pos, world.human_pos)
        np.testing.assert_array_equal(plain.human_goal, world.human_goal)
        assert world.obstacles == () and world.human_model is None


def test_model_shares_give_whole_counts_in_list_order():
    world = WorldConfig(human_models=("orca", "social_force", "standing"), model_shares=(0.5, 0.3, 0.2))
    models = model_of_each(world, SIM, 7)  # 3.5, 2.1, 1.4 -> 4, 2, 1 by largest remainder
    assert [HUMAN_MODELS[m] for m in models] == ["orca"] * 4 + ["social_force"] * 2 + ["standing"]
    assert (model_of_each(WorldConfig(), SimConfig(human_policy="constant_velocity"), 2) == 2).all()


def test_groups_start_side_by_side_share_a_pace_and_head_the_same_way():
    world = WorldConfig(human_models=("orca",), model_shares=(1.0,), group_size=3, human_v_pref_range=(0.5, 1.5))
    spec = sample_episode(case_rng("test", 0), SimConfig(n_humans=6), "test", world)
    assert spec.human_group.tolist() == [0, 0, 0, 3, 3, 3]
    for lead in (0, 3):
        members = [lead, lead + 1, lead + 2]
        assert len(set(spec.human_v_pref[members].tolist())) == 1
        offsets_start = spec.human_pos[members] - spec.human_pos[lead]
        offsets_goal = spec.human_goal[members] - spec.human_goal[lead]
        np.testing.assert_allclose(offsets_start, offsets_goal)
        assert (np.linalg.norm(offsets_start[1:], axis=1) < 2.0).all()


def test_standing_humans_stand_at_their_goals_and_replaying_ones_follow_their_tracks():
    world = WorldConfig(human_models=("standing", "replay"), model_shares=(0.5, 0.5))
    spec = sample_episode(case_rng("test", 1), SimConfig(n_humans=4), "test", world)
    standing = spec.human_model == HUMAN_MODELS.index("standing")
    np.testing.assert_array_equal(spec.human_pos[standing], spec.human_goal[standing])
    for i in np.flatnonzero(~standing):
        np.testing.assert_array_equal(spec.human_pos[i], spec.human_tracks[i][0])
        np.testing.assert_array_equal(spec.human_goal[i], spec.human_tracks[i][-1])
    check_valid(spec, SimConfig(n_humans=4))


@pytest.mark.parametrize(
    ("sim", "world", "message"),
    [
        (SIM, WorldConfig(scene="corridor", door_width_m=0.5), "the robot has no way"),
        (SimConfig(n_humans=60), WorldConfig(scene="corridor"), "cannot place 60 humans"),
        (SIM, WorldConfig(obstacles=((-4.0, -1.0, -3.5, -1.0, -3.5, 1.0, -4.0, 1.0),)), "the robot has no way"),
    ],
)
def test_impossible_requests_are_one_line_errors(sim, world, message):
    with pytest.raises(ScenarioError, match=message) as err:
        sample_episode(case_rng("test", 0), sim, "test", world)
    assert "\n" not in str(err.value)


def run_checked(world_cfg, sim, cases, phase="train"):
    """Run episodes with a robot standing still; return the smallest human clearance from any obstacle."""
    world = CrowdWorld(sim, OrcaConfig(), 1, world_cfg)
    worst = np.inf
    for i in cases:
        spec = sample_episode(case_rng(phase, i), sim, phase, world_cfg)
        world.reset(0, spec)
        segs = segments_of(spec.obstacles)
        while not world.done[0]:
            world.step(np.zeros((1, 2)))
            c = clearance(world.state.human_pos[0], spec.obstacles, segs) - world.state.human_radius[0]
            worst = min(worst, float(c.min()))
    return worst


OBSTACLE_CROWDS = [
    dataclasses.replace(WORLDS["corridor"], **MIXED),
    WORLDS["room"],
    WORLDS["random_obstacles"],
    WorldConfig(scene="room", human_models=("social_force",), model_shares=(1.0,), group_size=2),
]


def test_no_human_is_ever_inside_an_obstacle():
    sim = SimConfig(n_humans=6, time_limit_s=10.0)
    for k, world_cfg in enumerate(OBSTACLE_CROWDS):
        assert run_checked(world_cfg, sim, range(k * 5, k * 5 + 5)) >= -1e-6


@pytest.mark.slow
@pytest.mark.parametrize("k", range(len(OBSTACLE_CROWDS)))
def test_no_human_is_ever_inside_an_obstacle_over_1000_episodes(k):
    """250 episodes in each of the four obstacle crowds; one test per crowd, so test workers share them."""
    sim = SimConfig(n_humans=6, time_limit_s=8.0)  # 32 steps: most wall contacts come early; CI runs slow tests
    assert run_checked(OBSTACLE_CROWDS[k], sim, range(1000 + k * 250, 1000 + (k + 1) * 250)) >= -1e-6


def test_size_and_width_settings_shape_the_scene():
    boxes = sample_episode(
        case_rng("test", 0), SIM, "test", WorldConfig(scene="random_obstacles", obstacle_size_m=(0.3, 0.3))
    )
    for b in boxes.obstacles:  # square boxes; drawn sides of 0.3 m give a 0.3 m square
        np.testing.assert_allclose(np.ptp(b, axis=0), [0.3, 0.3])
    wide = sample_episode(case_rng("test", 0), SIM, "test", WorldConfig(scene="corridor", corridor_width_m=6.0))
    assert np.abs(np.concatenate(wide.obstacles)[:, 1]).max() == 3.0


def test_speed_and_radius_ranges_are_drawn_per_human():
    world = WorldConfig(human_v_pref_range=(0.5, 0.7), human_radius_range=(0.2, 0.25))
    spec = sample_episode(case_rng("test", 0), SimConfig(n_humans=8), "test", world)
    assert ((0.5 <= spec.human_v_pref) & (spec.human_v_pref <= 0.7)).all() and len(set(spec.human_v_pref)) == 8
    assert ((0.2 <= spec.human_radius_m) & (spec.human_radius_m <= 0.25)).all()


def test_a_user_tracks_file_and_its_frame_period(tmp_path):
    path = tmp_path / "walk.txt"
    path.write_text("".join(f"{10 * k} 1 {-2.0 + 0.5 * k} 3.0\n" for k in range(9)))  # 0.5 m per frame period
    world = WorldConfig(human_models=("replay",), model_shares=(1.0,), tracks_file=str(path), tracks_frame_s=1.0)
    spec = sample_episode(case_rng("test", 0), SimConfig(n_humans=1), "test", world)
    steps = np.diff(spec.human_tracks[0], axis=0)
    np.testing.assert_allclose(steps, np.tile([0.125, 0.0], (len(steps), 1)))  # 0.5 m/s at 0.25 s steps


def test_tracks_centre_moves_a_recording_onto_the_crossing(tmp_path):
    path = tmp_path / "far.txt"  # a recording in its camera's frame, 20 m from the crossing
    path.write_text("".join(f"{10 * k} 1 {18.0 + 0.4 * k} 22.0\n{10 * k} 2 22.0 {18.0 + 0.4 * k}\n" for k in range(11)))
    world = WorldConfig(human_models=("replay",), model_shares=(1.0,), tracks_file=str(path))
    raw = sample_episode(case_rng("test", 0), SimConfig(n_humans=1), "test", world)
    assert raw.human_tracks[0].min() > 17.0  # as recorded
    centred = dataclasses.replace(world, tracks_centre=True)
    spec = sample_episode(case_rng("test", 0), SimConfig(n_humans=1), "test", centred)
    every = np.concatenate([t for t in spec.human_tracks])
    assert np.abs(every).max() <= 2.0 + 1e-9  # the bounding box [18, 22]^2 now spans [-2, 2]^2
    np.testing.assert_allclose(spec.human_tracks[0], raw.human_tracks[0] - 20.0)  # the same draw, shifted


def test_an_edited_tracks_file_is_read_again(tmp_path):
    path = tmp_path / "walk.txt"
    world = WorldConfig(human_models=("replay",), model_shares=(1.0,), tracks_file=str(path))
    path.write_text("0 1 0.0 3.0\n10 1 0.4 3.0\n")
    first = sample_episode(case_rng("test", 0), SimConfig(n_humans=1), "test", world)
    path.write_text("0 1 0.0 -3.0\n10 1 0.4 -3.0\n")
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 10**9))
    second = sample_episode(case_rng("test", 0), SimConfig(n_humans=1), "test", world)
    assert first.human_tracks[0][0, 1] == 3.0 and second.human_tracks[0][0, 1] == -3.0
