"""A replayed scene (``world.tracks_mode = "scene"``): pedestrians come and leave, the absent meet no one."""

import numpy as np
import pytest

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig
from crowdplan.config.world import HUMAN_MODELS
from crowdplan.scenarios import case_rng, sample_episode
from crowdplan.scenarios.recording import PARKED
from crowdplan.sim import CrowdWorld, EpisodeSpec
from crowdplan.sim.crowd import APPEAR_CLEARANCE_M
from crowdplan.sim.tracks import load_scene
from crowdplan.types import ABSENT_RADIUS

SCENE = WorldConfig(human_models=("replay",), model_shares=(1.0,), tracks_mode="scene")
SIM = SimConfig(n_humans=3)
ROWS = SIM.max_steps + 1


def _track(first: int, last: int, start, step) -> np.ndarray:
    """A track with a row per step, NaN outside ``first..last``, walking ``step`` metres a step."""
    out = np.full((ROWS, 2), np.nan)
    k = np.arange(first, last + 1)
    out[first : last + 1] = np.asarray(start) + (k - first)[:, None] * np.asarray(step)
    return out


def _spec(tracks) -> EpisodeSpec:
    starts = np.stack([t[np.isfinite(t[:, 0])][0] if np.isfinite(t[:, 0]).any() else PARKED for t in tracks])
    n = len(tracks)
    return EpisodeSpec(
        robot_pos=np.array([0.0, -4.0]),
        robot_goal=np.array([0.0, 4.0]),
        robot_radius_m=0.3,
        robot_v_pref=1.0,
        robot_theta=np.pi / 2,
        human_pos=starts,
        human_goal=starts.copy(),
        human_radius_m=np.full(n, 0.3),
        human_v_pref=np.ones(n),
        human_model=np.full(n, HUMAN_MODELS.index("replay")),
        human_waypoints=tuple(s[None].copy() for s in starts),
        human_tracks=tuple(tracks),
    )


# h0 stands aside all episode; h1 comes at step 10 where the robot then is, walks left and leaves at
# step 40; h2 waits (absent) on the robot's path until step 4, when the robot has driven through it.
TRACKS = (
    _track(0, ROWS - 1, [5.0, 5.0], [0.0, 0.0]),
    _track(10, 40, [0.0, -1.5], [-0.1, 0.0]),
    _track(30, 35, [0.0, -3.5], [0.0, 0.0]),
)


def _run(batch_size: int):
    world = CrowdWorld(SIM, OrcaConfig(), batch_size, SCENE)
    for b in range(batch_size):
        world.reset(b, _spec(TRACKS))
    radius, pos, gaps = [world.state.human_radius.copy()], [world.state.human_pos.copy()], []
    for _ in range(40):
        events = world.step(np.tile([0.0, 1.0], (batch_size, 1)) * 0.5)  # up the y axis at 0.5 m/s
        assert not events.collision.any()
        radius.append(world.state.human_radius.copy())
        pos.append(world.state.human_pos.copy())
        gaps.append(events.min_separation_m.copy())
    return np.stack(radius), np.stack(pos), np.stack(gaps)


@pytest.mark.parametrize("batch_size", [1, 2])  # the one-slot path and the batched path
def test_pedestrians_come_and_leave_and_the_absent_meet_no_one(batch_size):
    radius, pos, gaps = _run(batch_size)
    np.testing.assert_array_equal(radius[:, :, 0], 0.3)  # h0: there throughout
    # h1's first row (step 10) lies 0.5 m from where the robot's centre then is: it waits until its
    # recorded position is clear of the robot by APPEAR_CLEARANCE_M, then comes in where its track is.
    robot_y = -4.0 + 0.125 * np.arange(41)
    track = TRACKS[1]
    clear = np.hypot(track[:41, 0], track[:41, 1] - robot_y) - 0.6 >= APPEAR_CLEARANCE_M
    came = int(np.flatnonzero(clear & np.isfinite(track[:41, 0]))[0])
    assert came > 10
    np.testing.assert_array_equal(radius[:came, 0, 1], ABSENT_RADIUS)
    np.testing.assert_array_equal(radius[came:, 0, 1], 0.3)  # there until its last row, step 40
    np.testing.assert_allclose(pos[came:, 0, 1], track[came:41], atol=1e-9)
    # h2 sits on the robot's path while absent (steps 0-29) and the robot drives through it: no collision.
    np.testing.assert_array_equal(radius[:30, 0, 2], ABSENT_RADIUS)
    assert (gaps[:8] > 1.0).all()  # only h0, far aside, counts before h1 comes
    if batch_size == 2:
        np.testing.assert_array_equal(radius[:, 0], radius[:, 1])
        np.testing.assert_array_equal(pos[:, 0], pos[:, 1])


def test_one_slot_and_batched_worlds_give_the_same_scene():
    r1, p1, g1 = _run(1)
    r2, p2, g2 = _run(2)
    np.testing.assert_array_equal(r1[:, 0], r2[:, 0])
    np.testing.assert_array_equal(p1[:, 0], p2[:, 0])
    np.testing.assert_array_equal(g1[:, 0], g2[:, 0])


def _write_scene(tmp_path):
    """Pedestrian 1 walks frames 0-100, 2 frames 40-140, 3 frames 1000-1100 (later than any window)."""
    rows = [f"{f} 1 {-3.0 + 0.04 * f} 2.0" for f in range(0, 101, 10)]
    rows += [f"{f} 2 3.0 {-3.0 + 0.04 * (f - 40)}" for f in range(40, 141, 10)]
    rows += [f"{f} 3 -3.0 {-3.0 + 0.04 * (f - 1000)}" for f in range(1000, 1101, 10)]
    path = tmp_path / "scene.txt"
    path.write_text("\n".join(rows) + "\n")
    return path


def test_load_scene_keeps_the_recording_s_clock(tmp_path):
    scene = load_scene(_write_scene(tmp_path), frame_s=0.4, time_step_s=0.2)
    assert [k for k, _ in scene] == [0, 8, 200]  # frame 40 is 1.6 s in, step 8; frame 1000 is 40 s in
    assert [len(t) for _, t in scene] == [21, 21, 21]  # 4 s each, a row per 0.2 s
    np.testing.assert_allclose(scene[1][1][:2], [[3.0, -3.0], [3.0, -2.8]])


def test_a_drawn_window_is_the_recording_as_it_happened(tmp_path):
    world = WorldConfig(
        human_models=("replay",), model_shares=(1.0,), tracks_mode="scene", tracks_file=str(_write_scene(tmp_path))
    )
    sim = SimConfig(n_humans=3)
    met = 0
    for case in range(20):
        spec = sample_episode(case_rng("test", case), sim, "test", world)
        rows = [np.isfinite(t[:, 0]) for t in spec.human_tracks]
        assert all(len(t) == sim.max_steps + 1 for t in spec.human_tracks)
        assert sum(r.any() for r in rows) >= 1  # a window starts where someone is in the recording
        for t, r, start in zip(spec.human_tracks, rows, spec.human_pos, strict=True):
            if r.any():
                assert r[np.argmax(r) :].sum() == r.sum() == np.ptp(np.flatnonzero(r)) + 1  # one stay, unbroken
                np.testing.assert_array_equal(start, t[r][0])
            else:
                np.testing.assert_array_equal(start, PARKED)  # a slot left over waits far away, absent
        # Pedestrians 1 and 2 overlap by 2.4 s; at a step where both are there, each is where the recording
        # has it at that time: 1 at x = -3 + t, 2 at y = -3 + (t - 1.6 s) (1 m/s), so x1 - y2 = 1.6 m.
        one = [t for t in spec.human_tracks if np.isfinite(t[:, 0]).any() and np.nanmax(np.abs(t[:, 1] - 2.0)) < 1e-9]
        two = [t for t in spec.human_tracks if np.isfinite(t[:, 0]).any() and np.nanmax(np.abs(t[:, 0] - 3.0)) < 1e-9]
        if one and two:
            both = np.isfinite(one[0][:, 0]) & np.isfinite(two[0][:, 0])
            np.testing.assert_allclose(one[0][both, 0] - two[0][both, 1], 1.6, atol=1e-9)
            met += bool(both.any())
    assert met  # some window holds both


def test_more_pedestrians_than_slots_keeps_those_nearest_the_robot_s_path(tmp_path):
    path = tmp_path / "many.txt"
    # Five standing pedestrians, 1 to 5 m beside the robot's path (the y axis), there throughout.
    path.write_text("".join(f"{f} {i} {float(i)} 0.0\n" for i in range(1, 6) for f in range(0, 2001, 10)))
    world = WorldConfig(human_models=("replay",), model_shares=(1.0,), tracks_mode="scene", tracks_file=str(path))
    spec = sample_episode(case_rng("test", 0), SimConfig(n_humans=2), "test", world)
    assert sorted(float(p[0]) for p in spec.human_pos) == [1.0, 2.0]


def test_the_gymnasium_env_steps_a_scene_within_its_observation_space():
    import gymnasium as gym

    import crowdplan.envs  # noqa: F401  (registers the ids)

    scene = ["sim.n_humans=20", 'world.human_models=["replay"]', "world.model_shares=[1]", 'world.tracks_mode="scene"']
    env = gym.make("crowdplan/CircleCrossing-v0", overrides=scene, observation="structured").unwrapped
    obs, _ = env.reset(seed=0)
    masks = [obs["mask"]]
    for _ in range(20):
        obs, _, done, truncated, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        masks.append(obs["mask"])
        if done or truncated:
            break
    absent = np.stack(masks) == 0
    assert absent.any() and not absent.all()  # the shipped example's 12 walkers fill some of the 20 slots
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)
