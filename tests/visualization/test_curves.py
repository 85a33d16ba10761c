import json

import matplotlib.image as mpimg
import numpy as np
import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.visualization.curves import (
    convergence_episode,
    find_runs,
    level_episode,
    moving_average,
    plot_training_curves,
    shared_level,
    training_curves_figure,
)


def write_run(folder, algo, rewards, outcomes):
    folder.mkdir(parents=True)
    (folder / "run.json").write_text(json.dumps({"algo": algo, "seed": 0}))
    with open(folder / "metrics.jsonl", "w") as fh:
        for i, (r, o) in enumerate(zip(rewards, outcomes, strict=True), 1):
            fh.write(json.dumps({"episode": i, "reward": r, "return": r, "outcome": o, "time_s": 10.0}) + "\n")
    return folder


def test_moving_average_by_hand():
    assert np.allclose(moving_average([1, 2, 3, 4, 5], 2), [1, 1.5, 2.5, 3.5, 4.5])
    assert np.allclose(moving_average([1, 2, 3], 10), [1, 1.5, 2])
    with pytest.raises(CrowdplanError):
        moving_average([1.0], 0)


def test_convergence_episode_by_hand():
    # range 1.0 -> band 0.1 around the final 1.0: the curve is inside from the 4th point (0.95) on.
    y = [0.0, 0.5, 0.8, 0.95, 1.05, 0.98, 1.0]
    assert convergence_episode(y, tolerance=0.1) == 4
    assert convergence_episode(y, episodes=np.arange(10, 80, 10), tolerance=0.1) == 40
    assert convergence_episode(y, tolerance=0.01) == 7  # only the last point is within 1%
    assert convergence_episode(y, tolerance=0.1, hold=5) is None  # inside for 4 points only
    assert convergence_episode([2.0, 2.0]) == 1  # flat from the start
    assert convergence_episode([]) is None


def test_shared_level_never_calls_a_flat_failing_curve_converged():
    learner = [-0.2, 0.1, 0.5, 0.9, 1.0]
    flat = [0.0, 0.0, 0.0, 0.0, 0.0]
    level = shared_level([learner[-1], flat[-1]], [learner[0], flat[0]])
    assert abs(level - (-0.2 + 0.9 * 1.2)) < 1e-12  # 0.88
    assert level_episode(learner, level) == 4
    assert level_episode(learner, level, episodes=np.array([5, 10, 15, 20, 25])) == 20
    assert level_episode(flat, level) is None
    assert convergence_episode(flat) == 1  # the band criterion alone would call it converged at once


def test_plot_overlays_runs_and_reports_convergence(tmp_path):
    rng = np.random.default_rng(0)
    n = 400
    p = np.clip(np.arange(n) / 200, 0, 1)  # success probability rises, then holds
    outcomes = np.where(rng.random(n) < p, "success", "collision")
    rewards = np.where(outcomes == "success", 1.0, -0.25)
    write_run(tmp_path / "repro" / "a2cmp", "a2cmp", rewards.tolist(), outcomes.tolist())
    write_run(tmp_path / "repro" / "dvl", "dvl", rewards[::-1].tolist(), outcomes[::-1].tolist())
    assert [r.name for r in find_runs([tmp_path / "repro"])] == ["a2cmp", "dvl"]
    out = tmp_path / "curves.png"
    summaries = plot_training_curves([tmp_path / "repro"], out, window=20, width_in=4, height_in=4, dpi=30)
    assert mpimg.imread(out).shape[:2] == (120, 120)
    assert [s.label for s in summaries] == ["a2cmp", "dvl"]
    a2cmp, dvl = summaries
    assert a2cmp.episodes == n and a2cmp.final_success_rate > 0.8
    assert a2cmp.convergence_episode is not None and 150 < a2cmp.convergence_episode < n
    fig, again = training_curves_figure([tmp_path / "repro"], window=20, dpi=20)
    assert len(fig.axes) == 3 and again == summaries


def test_not_a_run_folder(tmp_path):
    with pytest.raises(CrowdplanError, match="metrics.jsonl"):
        find_runs([tmp_path])


def test_a_run_keeps_its_colour_whatever_the_order_of_runs(tmp_path):
    n = 30
    dvl = write_run(tmp_path / "dvl", "dvl", [0.0] * n, ["timeout"] * n)
    a2 = write_run(tmp_path / "a2cmp", "a2cmp", [1.0] * n, ["success"] * n)
    noil = write_run(tmp_path / "a2cmp_noil", "a2cmp_noil", [0.5] * n, ["success"] * n)

    def colours(order):
        fig, _ = training_curves_figure(order, window=5)
        return {line.get_label(): line.get_color() for line in fig.axes[0].get_lines() if line.get_label()[0] != "_"}

    first, second = colours([dvl, noil, a2]), colours([tmp_path])  # reproduce order vs the report's sorted order
    assert first == second and len(set(first.values())) == 3


def test_two_runs_of_one_algorithm_get_two_colours(tmp_path):
    from crowdplan.visualization.common import run_colors

    assert run_colors(["dvl", "dvl", "other"])[0] == run_colors(["dvl"])[0]
    assert len(set(run_colors(["dvl", "dvl", "other", "other"]))) == 4


@pytest.mark.parametrize("episodes", [[1, 2, 2, 3], [1, 3, 2, 4]])
def test_plot_and_report_refuse_a_log_with_duplicated_or_out_of_order_episodes(tmp_path, capsys, episodes):
    from crowdplan.cli.main import main

    run = write_run(tmp_path / "run", "dvl", [0.0] * 4, ["timeout"] * 4)
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    text = "".join(json.dumps({**r, "episode": e}) + "\n" for r, e in zip(rows, episodes, strict=True))
    (run / "metrics.jsonl").write_text(text)
    with pytest.raises(CrowdplanError, match="duplicated or out of order"):
        plot_training_curves([run], tmp_path / "c.png", window=2, dpi=10)
    assert main(["report", str(run), "--out", str(tmp_path / "r.html")]) == 2
    assert "duplicated or out of order" in capsys.readouterr().err
