import matplotlib.image as mpimg

from crowdplan.visualization.scenario import scenario_figure, scenario_grid


def test_scenario_figure_size_and_content(tmp_path, records):
    out = tmp_path / "scenario.png"
    fig = scenario_figure(records[0], out, size_in=3.0, dpi=40)
    img = mpimg.imread(out)
    assert img.shape[:2] == (120, 120) and img[..., :3].std() > 0.05
    ax = fig.axes[0]
    n = records[0].humans.shape[1]
    # the circle of the scenario + robot + one circle per human (+ their dashed goal arrows)
    circles = [p for p in ax.patches if type(p).__name__ == "Circle"]
    assert len(circles) == 1 + 1 + n
    assert abs(circles[0].get_radius() - 4.0) < 1e-9  # inferred from the robot's start on the circle


def test_square_scenario_and_grid(tmp_path, records):
    out = tmp_path / "grid.png"
    fig = scenario_grid(records[:2], out, scenario="square_crossing", size_m=10.0, panel_in=2.0, dpi=30)
    assert len(fig.axes) == 2
    assert mpimg.imread(out).shape[:2] == (60, 120)
    assert any(type(p).__name__ == "Rectangle" and p.get_width() == 10.0 for p in fig.axes[0].patches)
