import dataclasses

import matplotlib.image as mpimg
import numpy as np
import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.visualization.common import collision_point
from crowdplan.visualization.trajectories import _label_steps, trajectory_figure, trajectory_grid


def _markers(fig, marker):
    return [ln for ax in fig.axes for ln in ax.lines if ln.get_marker() == marker and len(ln.get_xdata())]


def test_single_figure_has_the_requested_pixel_size(tmp_path, records):
    out = tmp_path / "case.png"
    trajectory_figure(records[0], out, size_in=3.0, dpi=40)
    img = mpimg.imread(out)
    assert img.shape[:2] == (120, 120)
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_grid_of_four_cases_is_two_by_two(tmp_path, records):
    out = tmp_path / "grid.png"
    fig = trajectory_grid(records, out, panel_in=2.0, dpi=30)
    assert len(fig.axes) == 4
    assert mpimg.imread(out).shape[:2] == (120, 120)


def test_collision_is_marked_with_a_red_x_only_when_it_happened(records, collided):
    assert not _markers(trajectory_figure(records[0], dpi=20), "X")
    (mark,) = _markers(trajectory_figure(collided, dpi=20), "X")
    assert np.allclose([mark.get_xdata()[0], mark.get_ydata()[0]], collision_point(collided))


def test_collision_point_is_where_the_circles_touch(collided):
    humans = collided.humans.copy()
    robot = collided.robot[-1, :2]
    humans[-1, 1, :2] = robot + [0.0, 0.6]  # human 1 (radius 0.3) touches the robot (radius 0.3) from above
    touching = dataclasses.replace(collided, humans=humans)
    assert np.allclose(collision_point(touching), robot + [0.0, 0.3])


def test_time_labels_every_k_steps_skip_an_agent_standing_still():
    xy = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0], [3, 0], [3, 0], [3, 0]])
    assert _label_steps(xy, np.full(7, 0.3), 2) == [0, 2, 4]  # 6 would sit on 4's label
    assert _label_steps(xy[:4], np.full(4, 0.3), 2) == [0, 2, 3]  # the last step is labelled
    assert _label_steps(xy, np.full(7, 0.3), 0) == []


def test_empty_grid_is_a_user_error():
    with pytest.raises(CrowdplanError):
        trajectory_grid([])
