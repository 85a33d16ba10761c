import imageio.v3 as iio
import numpy as np
import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.visualization import animation, video
from crowdplan.visualization.animation import pick_overlay
from crowdplan.visualization.video import frame_steps, render_frames, save_animation


def test_gif_has_many_frames_of_the_expected_size(tmp_path, records):
    out = save_animation(records[0], tmp_path / "ep.gif", size_in=2.0, dpi=30, max_frames=4, hold_s=0, progress=False)
    frames = iio.imread(out, index=None)
    assert frames.shape[0] > 1 and frames.shape[1:3] == (60, 60)
    assert frames[0].std() > 5 and not np.array_equal(frames[0], frames[-1])  # the agents move


def test_overlay_and_attention_are_drawn_when_recorded(with_extras):
    from crowdplan.envs.actions import ActionSet

    plain = next(render_frames(with_extras, size_in=2.0, dpi=30, overlay="none"))
    frames = list(render_frames(with_extras, size_in=2.0, dpi=30, max_frames=2))
    assert plain.shape == (60, 60, 3)
    assert frames[0].shape[0] == 60 and frames[0].shape[1] > 90  # the heat-map panel widens the frame
    assert pick_overlay(with_extras, "auto", ActionSet()) == "action_probs"
    assert pick_overlay(with_extras, "action_values", ActionSet()) == "action_values"


def test_asking_for_a_missing_overlay_is_an_error(records):
    from crowdplan.envs.actions import ActionSet

    assert pick_overlay(records[0], "auto", ActionSet()) is None
    with pytest.raises(CrowdplanError, match="no extras"):
        pick_overlay(records[0], "action_values", ActionSet())


def test_frame_steps_thin_and_keep_the_last(records):
    rec = records[0]
    last = rec.robot.shape[0] - 1
    assert frame_steps(rec) == list(range(last + 1))
    thin = frame_steps(rec, max_frames=4)
    assert thin[0] == 0 and thin[-1] == last and len(thin) <= 5


def test_mp4_with_ffmpeg(tmp_path, records):
    pytest.importorskip("imageio_ffmpeg")
    out = save_animation(records[0], tmp_path / "ep.mp4", size_in=2.0, dpi=30, max_frames=4, progress=False)
    assert out.suffix == ".mp4" and out.stat().st_size > 0


def test_mp4_falls_back_to_gif_without_ffmpeg(tmp_path, records, monkeypatch, capsys):
    monkeypatch.setattr(video, "find_ffmpeg", lambda: None)
    out = save_animation(records[0], tmp_path / "ep.mp4", size_in=2.0, dpi=30, max_frames=3, progress=False)
    assert out == tmp_path / "ep.gif" and out.is_file()
    assert "no ffmpeg" in capsys.readouterr().err


def test_unknown_format_is_refused(tmp_path, records):
    with pytest.raises(CrowdplanError, match=".gif or .mp4"):
        save_animation(records[0], tmp_path / "ep.avi", progress=False)


@pytest.mark.parametrize("kinematics", ["holonomic", "unicycle"])
def test_overlay_cells_are_centred_on_the_action_sets_own_headings(with_extras, kinematics):
    from crowdplan.config import ActionConfig, SimConfig
    from crowdplan.envs.actions import ActionSet

    actions = ActionSet(ActionConfig(), SimConfig(kinematics=kinematics))
    frames = animation.EpisodeFrames(
        with_extras,
        size_in=2.0,
        dpi=30,
        overlay="action_values",
        actions=actions,
        trail_steps=None,
        arrow_s=1.0,
        title=None,
    )
    theta = frames.mesh.get_coordinates()[0, :, 0]
    np.testing.assert_allclose((theta[:-1] + theta[1:]) / 2, actions.headings, atol=1e-9)
