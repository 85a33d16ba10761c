"""ETH/UCY track files: parsing, frame periods, resampling and one-line errors."""

from importlib import resources

import numpy as np
import pytest

from crowdplan.sim.tracks import TracksError, load_tracks, read_tracks


def write(tmp_path, text, name="tracks.txt"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_whitespace_and_comma_separated_rows_and_frames_stepping_by_ten(tmp_path):
    p = write(tmp_path, "# comment\n0\t1\t0.0\t0.0\n10, 1, 0.4, 0.0\n20 1 0.8 0.4\n\n0 2 5 5\n10 2 5 6\n7 3 1 1\n")
    tracks = read_tracks(p)
    assert sorted(tracks) == [1, 2]  # pedestrian 3 is seen once: nothing to replay
    resampled = load_tracks(p, frame_s=0.4, time_step_s=0.2)
    # Pedestrian 1: 0.4 s per 10 frames, so 0.8 s of track gives 5 samples every 0.2 s.
    np.testing.assert_allclose(resampled[0], [[0.0, 0.0], [0.2, 0.0], [0.4, 0.0], [0.6, 0.2], [0.8, 0.4]])
    np.testing.assert_allclose(resampled[1], [[5.0, 5.0], [5.0, 5.5], [5.0, 6.0]])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0 1 0.0\n", "line 1: expected four columns"),
        ("0 1 a 0.0\n", "line 1: expected numbers"),
        ("0 1 0 0\n0 1 nan 0\n", "line 2: expected four finite numbers"),
        ("0 1 0 0\n0 1 1 0\n", "two rows for one frame"),
        ("0 1 0 0\n", "no pedestrian is seen in two or more frames"),
    ],
)
def test_malformed_files_are_one_line_errors(tmp_path, text, message):
    with pytest.raises(TracksError, match=message) as err:
        read_tracks(write(tmp_path, text))
    assert "\n" not in str(err.value)


def test_missing_file_names_the_setting(tmp_path):
    with pytest.raises(TracksError, match="world.tracks_file"):
        read_tracks(tmp_path / "nope.txt")


def test_the_shipped_example_loads_as_walkers_at_walking_speed():
    with resources.as_file(resources.files("crowdplan") / "data" / "eth_ucy_example.txt") as p:
        tracks = load_tracks(p, frame_s=0.4, time_step_s=0.25)
    assert len(tracks) == 12
    speeds = np.concatenate([np.linalg.norm(np.diff(t, axis=0), axis=1) / 0.25 for t in tracks])
    assert 0.5 < speeds.mean() < 1.6 and speeds.max() < 2.0
