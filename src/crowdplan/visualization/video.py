"""Writing an episode's frames to a file: GIF with imageio, MP4 through ffmpeg (imageio-ffmpeg).

The frames themselves are drawn by :mod:`crowdplan.visualization.animation`. MP4 needs an
ffmpeg executable, looked up at run time through the ``imageio-ffmpeg`` wheel (which also
honours ``IMAGEIO_FFMPEG_EXE``); without one the animation is written as a GIF beside the
requested path and a message says so. No tool path is hard-coded.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.rollout import EpisodeRecord
from crowdplan.visualization.animation import EpisodeFrames, pick_overlay


def frame_steps(record: EpisodeRecord, stride: int = 1, max_frames: int | None = None) -> list[int]:
    """State indices to draw: every ``stride``-th (thinned further to ``max_frames``), always with the last."""
    last = record.robot.shape[0] - 1
    stride = max(1, stride)
    if max_frames is not None and max_frames >= 2:
        stride = max(stride, -(-last // (max_frames - 1)))
    steps = list(range(0, last + 1, stride))
    return steps if steps[-1] == last else [*steps, last]


def render_frames(
    record: EpisodeRecord,
    *,
    size_in: float = 5.0,
    dpi: int = 80,
    stride: int = 1,
    max_frames: int | None = None,
    overlay: str | None = "auto",
    actions: ActionSet | None = None,
    trail_steps: int | None = None,
    arrow_s: float = 1.0,
    title: str | None = None,
    progress: bool = False,
) -> Iterator[np.ndarray]:
    """Yield the frames (H, W, 3) uint8 of an episode; ``size_in*dpi`` pixels high, wider with an overlay."""
    actions = actions or ActionSet()
    key = pick_overlay(record, overlay, actions)
    frames = EpisodeFrames(
        record,
        size_in=size_in,
        dpi=dpi,
        overlay=key,
        actions=actions,
        trail_steps=trail_steps,
        arrow_s=arrow_s,
        title=title,
    )
    steps = frame_steps(record, stride, max_frames)
    if progress:
        from tqdm import tqdm

        steps = tqdm(steps, desc=f"animate case {record.case.index}", unit="frame", leave=False)
    for k in steps:
        yield frames.render(k)


def find_ffmpeg() -> str | None:
    """Path of an ffmpeg executable from the ``imageio-ffmpeg`` wheel (or ``IMAGEIO_FFMPEG_EXE``), or None."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # ImportError, or RuntimeError when the wheel has no binary for this platform
        return None


def _pad16(frame: np.ndarray) -> np.ndarray:
    """H.264 with yuv420p wants sizes divisible by 16; pad with white instead of letting ffmpeg rescale."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, -h % 16), (0, -w % 16), (0, 0)), constant_values=255)


def save_animation(
    record: EpisodeRecord,
    path: str | Path,
    *,
    fps: float | None = None,
    hold_s: float = 1.0,
    progress: bool = True,
    **frame_kw,
) -> Path:
    """Write the episode as ``.gif`` or ``.mp4`` and return the path actually written.

    Args:
        record: the episode.
        path: output file; the suffix picks the format.
        fps: frames per second; by default real time (one frame per drawn step).
        hold_s: how long the last frame (with the outcome) stays on screen.
        progress: show a progress bar over frames.
        **frame_kw: passed to :func:`render_frames` (size_in, dpi, stride, max_frames, overlay, ...).
    """
    path = Path(path)
    fmt = path.suffix.lower()
    if fmt not in (".gif", ".mp4"):
        raise CrowdplanError(f"cannot write an animation to {str(path)!r}; use a .gif or .mp4 file name")
    steps = frame_steps(record, frame_kw.get("stride", 1), frame_kw.get("max_frames"))
    step_s = record.time_step_s * (steps[1] - steps[0] if len(steps) > 1 else 1)
    fps = fps or 1.0 / step_s
    frames = list(render_frames(record, progress=progress, **frame_kw))
    frames += [frames[-1]] * int(round(hold_s * fps))
    path.parent.mkdir(parents=True, exist_ok=True)
    if fmt == ".mp4":
        exe = find_ffmpeg()
        if exe is not None:
            import imageio.v2 as imageio

            with imageio.get_writer(
                path,
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                pixelformat="yuv420p",
                macro_block_size=1,
                ffmpeg_log_level="error",
            ) as writer:
                for f in frames:
                    writer.append_data(_pad16(f))  # type: ignore[attr-defined]  # imageio's stub: base class
            return path
        gif = path.with_suffix(".gif")
        print(
            f"crowdplan: no ffmpeg found for {path.name} (pip install imageio-ffmpeg, or set IMAGEIO_FFMPEG_EXE); "
            f"wrote a GIF instead: {gif}",
            file=sys.stderr,
        )
        path = gif
    import imageio.v3 as iio

    iio.imwrite(path, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)  # pillow: ms per frame
    return path
