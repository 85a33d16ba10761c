"""The render, plot and report subcommands end to end on tiny episodes."""

import imageio.v3 as iio
import matplotlib.image as mpimg

from crowdplan.cli.main import main
from crowdplan.records import save_records

from .test_curves import write_run

TINY = ["--set", "sim.n_humans=3", "--set", "sim.time_limit_s=3.0"]


def test_render_a_case_and_a_grid(tmp_path):
    out = tmp_path / "case7.png"
    assert main(["render", "--policy", "orca", "--case", "7", "--out", str(out), "--dpi", "20", *TINY]) == 0
    assert mpimg.imread(out).shape[:2] == (120, 120)
    grid = tmp_path / "grid.png"
    assert main(["render", "--cases", "0,1,2,3", "--out", str(grid), "--dpi", "10", *TINY]) == 0
    assert mpimg.imread(grid).shape[:2] == (80, 80)


def test_render_from_records_animation_and_scenario(tmp_path, records, tiny_cfg, capsys):
    path = save_records(records, tmp_path / "recs.npz", tiny_cfg)
    gif = tmp_path / "ep.gif"
    assert (
        main(["render", "--records", str(path), "--case", "2", "--animate", str(gif), "--dpi", "20", "--stride", "6"])
        == 0
    )
    assert iio.imread(gif, index=None).shape[0] > 1
    scen = tmp_path / "scen.png"
    assert main(["render", "--records", str(path), "--scenario-figure", "--out", str(scen), "--dpi", "20"]) == 0
    assert scen.is_file()
    assert main(["render", "--records", str(path), "--case", "99", "--out", str(scen)]) == 2
    assert "no case 99" in capsys.readouterr().err
    assert main(["render", "--policy", "orca"]) == 2  # nothing to write


def test_plot_and_report(tmp_path, capsys):
    run = write_run(tmp_path / "run", "mine", [0.0, 1.0] * 30, ["collision", "success"] * 30)
    out = tmp_path / "curves.png"
    assert main(["plot", str(run), "--out", str(out), "--window", "5", "--dpi", "20"]) == 0
    assert out.is_file() and "mine: 60 episodes" in capsys.readouterr().out
    rep = tmp_path / "report.html"
    assert main(["report", str(run), "--out", str(rep), "--animations", "0", "--dpi", "20", "--window", "5"]) == 0
    assert rep.is_file() and (tmp_path / "report.md").is_file()
