"""Replayed recordings (``world.human_models = ["replay"]``): a tracks file read once, and windows of it.

Two readings of one ETH/UCY file (docs/world.md, "Among recorded pedestrians"):
``walkers`` gives each pedestrian's track from its own first frame, and the crowd
of an episode takes independent tracks of it (:mod:`crowdplan.scenarios.crowd`);
``scene`` keeps the recording's clock, and an episode replays one window of it
as it happened (:func:`scene_window`).
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from crowdplan.config import SimConfig, WorldConfig
from crowdplan.scenarios.base import ScenarioError
from crowdplan.sim.obstacles import point_segment_distance
from crowdplan.sim.tracks import load_scene, load_tracks

EXAMPLE_TRACKS = "eth_ucy_example.txt"
WINDOW_TRIES = 50
PARKED = np.array([0.0, 60.0])  # where a slot no pedestrian of the window fills waits, absent, far from the scene


def recording(path: str, frame_s: float, dt: float, centre: bool, scene: bool = False):
    """Per pedestrian, its first step and positions ``(T, 2)`` (first step 0 without ``scene``); read-only."""
    if not path:
        with resources.as_file(resources.files("crowdplan") / "data" / EXAMPLE_TRACKS) as p:
            return _parsed(str(p), p.stat().st_mtime_ns, frame_s, dt, centre, scene)
    stamp = Path(path).stat().st_mtime_ns if Path(path).is_file() else -1  # a missing file: read_tracks says so
    return _parsed(path, stamp, frame_s, dt, centre, scene)


@lru_cache(maxsize=8)
def _parsed(path: str, stamp: int, frame_s: float, dt: float, centre: bool, scene: bool):
    """A tracks file read once per process (a recording of thousands of rows takes tens of ms to parse);
    ``stamp`` (its modification time) makes an edited file be read again."""
    rows = load_scene(path, frame_s, dt) if scene else [(0, t) for t in load_tracks(path, frame_s, dt)]
    if centre:
        every = np.concatenate([t for _, t in rows])
        middle = (every.min(axis=0) + every.max(axis=0)) / 2
        rows = [(k, t - middle) for k, t in rows]
    for _, t in rows:
        t.setflags(write=False)
    return tuple(rows)


def scene_window(rng, sim: SimConfig, world: WorldConfig, robot_pos, robot_goal, radius):
    """Tracks of one window of a recording, as it happened (``world.tracks_mode = "scene"``).

    The window starts at a random step at which someone is in the recording and
    lasts the episode's time limit. Its pedestrians fill the ``sim.n_humans``
    slots; if there are more, those passing nearest the robot's straight path are
    kept. Each slot's track has a row per step, NaN while its pedestrian is
    absent; slots left over are absent throughout. A window in which someone
    stands within reach of the robot's start is drawn again.
    """
    scene = recording(world.tracks_file, world.tracks_frame_s, sim.time_step_s, world.tracks_centre, scene=True)
    first = np.array([k for k, _ in scene])
    last = first + np.array([len(t) for _, t in scene]) - 1
    count = np.zeros(int(last.max()) + 2, dtype=int)
    np.add.at(count, first, 1)
    np.add.at(count, last + 1, -1)
    occupied = np.flatnonzero(np.cumsum(count)[:-1] > 0)
    rows, n = sim.max_steps + 1, sim.n_humans
    for _ in range(WINDOW_TRIES):
        g = int(occupied[rng.integers(len(occupied))])
        tracks = []
        for j in np.flatnonzero((first <= g + rows - 1) & (last >= g)).tolist():
            k0, t = scene[j]
            out = np.full((rows, 2), np.nan)
            lo, hi = max(g, k0), min(g + rows - 1, k0 + len(t) - 1)
            out[lo - g : hi - g + 1] = t[lo - k0 : hi - k0 + 1]
            tracks.append(out)
        if len(tracks) > n:
            path = np.array([[robot_pos, robot_goal]], dtype=float)  # the robot's straight line, as one segment
            near = [float(point_segment_distance(t[np.isfinite(t[:, 0])], path).min()) for t in tracks]
            tracks = [tracks[j] for j in sorted(np.argsort(near, kind="stable")[:n].tolist())]
        here = [i for i, t in enumerate(tracks) if np.isfinite(t[0, 0])]
        gap = np.array([np.linalg.norm(tracks[i][0] - robot_pos) for i in here])
        if not len(here) or np.all(gap >= sim.robot_radius_m + radius[here] + sim.discomfort_dist_m):
            break
    else:
        raise ScenarioError(
            "in every window drawn someone stands on the robot's start; move the crossing (sim.circle_radius_m) "
            "or centre the recording (world.tracks_centre)"
        )
    tracks += [np.full((rows, 2), np.nan)] * (n - len(tracks))
    seen = [t[np.isfinite(t[:, 0])] for t in tracks]
    starts = np.stack([s[0] if len(s) else PARKED for s in seen])
    goals = np.stack([s[-1] if len(s) else PARKED for s in seen])
    return starts.reshape(n, 2), goals.reshape(n, 2), tracks
