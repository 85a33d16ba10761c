"""Figure 4 in the paper's form: seeds averaged per method and distribution, convergence read off the mean."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.visualization.figure4 import figure4, markdown_table

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "figure4.py"


def _run(folder: Path, algo: str, rewards) -> Path:
    folder.mkdir(parents=True)
    (folder / "run.json").write_text(json.dumps({"algo": algo}))
    rows = [
        {"episode": i + 1, "reward": float(r), "outcome": "success" if r > 0 else "timeout"}
        for i, r in enumerate(rewards)
    ]
    (folder / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def test_seeds_are_averaged_over_common_episodes_and_convergence_is_read_off_the_mean(tmp_path):
    # Two seeds that step from 0 to 1 at episode 31 and 51; the second runs 20 episodes longer.
    a = _run(tmp_path / "a", "a2cmp_noil", np.r_[np.zeros(30), np.ones(70)])
    b = _run(tmp_path / "b", "a2cmp_noil", np.r_[np.zeros(50), np.ones(70)])
    flat = _run(tmp_path / "c", "dvl", np.zeros(40))
    fig, curves = figure4({"disc": [a, b], "circle": [flat]}, tmp_path / "f.png", window=1)
    assert (tmp_path / "f.png").stat().st_size > 1000
    noil = next(c for c in curves if c.algo == "a2cmp_noil")
    assert (noil.seeds, noil.episodes, noil.final_reward_ma) == (2, 100, 1.0)
    assert noil.convergence_episode == 51  # the mean reaches 1 (and stays) when the later seed does
    dvl = next(c for c in curves if c.algo == "dvl")
    assert dvl.convergence_episode == 1 and dvl.paper_convergence == 8000
    assert len(fig.axes) == 3 and [len(ax.lines) for ax in fig.axes] == [2, 2, 0]  # curve + convergence line
    table = markdown_table(curves)
    assert "| (b) A2CMP without IL | disc | 2 | 100 | 1.000 (highest) | 51 | ~6000 |" in table


def test_script_takes_reproduce_folders_and_writes_the_table(tmp_path):
    rep = tmp_path / "paper_s0"
    for algo in ("dvl", "a2cmp", "a2cmp_noil"):
        _run(rep / algo, algo, np.linspace(-0.2, 0.5, 50))
    spec = importlib.util.spec_from_file_location("figure4_script", SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    table = script.main(
        [
            "--group",
            "circle",
            str(rep),
            "--out",
            str(tmp_path / "f.png"),
            "--table",
            str(tmp_path / "t.md"),
            "--window",
            "10",
        ]
    )
    assert (tmp_path / "t.md").read_text() == table and table.count("| circle |") == 3


def test_a_folder_without_a_method_is_a_clear_error(tmp_path):
    d = tmp_path / "x"
    d.mkdir()
    (d / "metrics.jsonl").write_text('{"episode": 1, "reward": 0.0, "outcome": "timeout"}\n')
    with pytest.raises(CrowdplanError, match="run.json"):
        figure4({"circle": [d]})
    with pytest.raises(CrowdplanError, match="no curves"):
        markdown_table([])
