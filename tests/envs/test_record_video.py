"""Gymnasium's RecordVideo works on the env once the ``video`` extra (moviepy) is installed."""

from __future__ import annotations

import gymnasium as gym
import pytest

import crowdplan.envs  # noqa: F401  (registers the ids)


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy", reason="the video extra (moviepy) is not installed")
    env = gym.make("crowdplan/CircleCrossing-v0", render_mode="rgb_array", overrides=["sim.n_humans=2"])
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda ep: ep == 0, disable_logger=True
    )
    env.reset(seed=3)
    for _ in range(4):
        env.step(0)  # action 0 is "stop": a short, deterministic clip
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
