"""Replayed pedestrian tracks in the common ETH/UCY text format.

One observation a line: ``frame id x y`` (metres), separated by whitespace or
commas, as the ETH and UCY files distributed with Social-LSTM/Social-GAN are.
Lines that are empty or start with ``#`` are skipped. Frame numbers need not
count by one (ETH's step by 10): the smallest gap between consecutive frames of
any pedestrian is one frame period, ``frame_s`` seconds (0.4 s in ETH/UCY).
Tracks are resampled to the simulator's time step by linear interpolation.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from crowdplan.errors import CrowdplanError

_SPLIT = re.compile(r"[\s,]+")


class TracksError(CrowdplanError):
    """A tracks file is missing or malformed; the message names the file, the line and the fix."""


def read_tracks(path: str | Path) -> dict[int, np.ndarray]:
    """Rows ``(frame, x, y)`` per pedestrian id, sorted by frame."""
    p = Path(path)
    if not p.is_file():
        raise TracksError(f"tracks file {str(p)!r} does not exist; set world.tracks_file to an ETH/UCY text file")
    rows: dict[int, list[tuple[float, float, float]]] = {}
    for number, line in enumerate(p.read_text().splitlines(), 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        parts = [t for t in _SPLIT.split(text) if t]
        if len(parts) < 4:
            raise TracksError(f"{p.name} line {number}: expected four columns 'frame id x y', got {text!r}")
        try:
            frame, ident, x, y = (float(t) for t in parts[:4])
        except ValueError:
            raise TracksError(f"{p.name} line {number}: expected numbers 'frame id x y', got {text!r}") from None
        if not all(np.isfinite((frame, ident, x, y))):
            raise TracksError(f"{p.name} line {number}: expected four finite numbers 'frame id x y', got {text!r}")
        rows.setdefault(int(ident), []).append((frame, x, y))
    tracks = {}
    for ident, obs in rows.items():
        arr = np.asarray(sorted(obs))
        if len(arr) < 2:
            continue  # a pedestrian seen once has no motion to replay
        if np.any(np.diff(arr[:, 0]) <= 0):
            raise TracksError(f"{p.name}: pedestrian {ident} has two rows for one frame; keep one row per frame")
        tracks[ident] = arr
    if not tracks:
        raise TracksError(f"{p.name}: no pedestrian is seen in two or more frames; nothing to replay")
    return tracks


def load_tracks(path: str | Path, frame_s: float, time_step_s: float) -> list[np.ndarray]:
    """Each pedestrian's positions ``(T, 2)`` every ``time_step_s`` from its first frame, in id order."""
    tracks = read_tracks(path)
    period = _period(tracks)
    out = []
    for ident in sorted(tracks):
        a = tracks[ident]
        t = (a[:, 0] - a[0, 0]) / period * frame_s
        times = np.arange(0.0, t[-1] + 1e-9, time_step_s)
        out.append(np.stack([np.interp(times, t, a[:, 1]), np.interp(times, t, a[:, 2])], axis=1))
    return out


def load_scene(path: str | Path, frame_s: float, time_step_s: float) -> list[tuple[int, np.ndarray]]:
    """The recording on one clock: per pedestrian (id order), its first step and positions ``(T, 2)``.

    Step ``k`` is time ``k * time_step_s`` after the recording's first frame, so
    pedestrians keep their places in time relative to each other; each is sampled
    at the steps within its first and last frame (linear interpolation).
    """
    tracks = read_tracks(path)
    period = _period(tracks)
    first = min(float(a[0, 0]) for a in tracks.values())
    out = []
    for ident in sorted(tracks):
        a = tracks[ident]
        t = (a[:, 0] - first) / period * frame_s
        k0, k1 = int(np.ceil(t[0] / time_step_s - 1e-9)), int(np.floor(t[-1] / time_step_s + 1e-9))
        if k1 < k0:
            continue  # seen for less than one time step
        times = np.arange(k0, k1 + 1) * time_step_s
        out.append((k0, np.stack([np.interp(times, t, a[:, 1]), np.interp(times, t, a[:, 2])], axis=1)))
    return out


def _period(tracks: dict[int, np.ndarray]) -> float:
    """One frame period in frame numbers: the smallest gap between a pedestrian's consecutive frames."""
    return min(float(np.diff(a[:, 0]).min()) for a in tracks.values())
