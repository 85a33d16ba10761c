import json
import re

import numpy as np
import pytest

from crowdplan.config import save_config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.runner import evaluate
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.records import save_records
from crowdplan.visualization.report import write_report

FAST = {"animations": 1, "max_frames": 3, "dpi": 30, "window": 10, "progress": False}


def make_training_run(folder, cfg, algo="a2cmp", episodes=60):
    """A training-run folder as the trainers write it, with made-up but well-formed metrics."""
    folder.mkdir(parents=True)
    save_config(cfg, folder / "config.toml")
    (folder / "run.json").write_text(json.dumps({"algo": algo, "seed": 0, "command": "test"}))
    rng = np.random.default_rng(0)
    with open(folder / "metrics.jsonl", "w") as fh:
        for e in range(1, episodes + 1):
            outcome = "success" if rng.random() < e / episodes else "collision"
            reward = 1.0 if outcome == "success" else -0.25
            fh.write(
                json.dumps({"episode": e, "reward": reward, "return": 0.9 * reward, "outcome": outcome, "time_s": 9.0})
                + "\n"
            )
    return folder


def make_repro(root, cfg):
    """A reproduce folder: one sub-run, and ORCA evaluated on 3 test cases with its records saved."""
    make_training_run(root / "a2cmp", cfg)
    save_config(cfg, root / "config.toml")
    result = evaluate(cfg, OrcaPolicy(cfg.orca), 3)
    (root / "eval").mkdir()
    save_records(result.records, root / "eval" / "records_orca.npz", cfg)
    (root / "eval" / "summary.json").write_text(json.dumps({"orca": result.summary}))
    return root


def assert_self_contained(page: str):
    assert "http://" not in page and "https://" not in page
    assert not re.search(r"<(script|link|iframe|object|embed)\b", page, re.I)
    assert "@import" not in page and "url(" not in page
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)""", page, re.I)
    assert refs and all(r.startswith("data:") for r in refs)


def test_report_of_a_reproduce_folder(tmp_path, tiny_cfg):
    root = make_repro(tmp_path / "repro", tiny_cfg)
    html_path, md_path = write_report(root, tmp_path / "out" / "report.html", **FAST)
    page = html_path.read_text()
    assert_self_contained(page)
    assert "Table 3" in page and "0.99/0.00/0.01/12.5" in page  # the paper's ORCA row beside ours
    assert page.count("data:image/png;base64,") >= 3  # curves, trajectories, scenario
    assert "data:image/gif;base64," in page
    assert "n_humans = 3" in page  # the configuration
    md = md_path.read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(images) >= 4 and all((md_path.parent / p).is_file() for p in images)
    assert "| orca |" in md


def test_report_without_records_says_so_and_simulates_nothing(tmp_path, tiny_cfg, monkeypatch):
    import crowdplan.evaluation.runner
    import crowdplan.rollout

    def no_live_episodes(*args, **kwargs):
        raise AssertionError("a report must draw from records only")

    for module, name in (
        (crowdplan.rollout, "run_episodes"),
        (crowdplan.evaluation.runner, "run_episodes"),
        (crowdplan.evaluation.runner, "evaluate"),
    ):
        monkeypatch.setattr(module, name, no_live_episodes)
    run = make_training_run(tmp_path / "run", tiny_cfg)
    html_path, md_path = write_report(run, tmp_path / "report.html", **FAST)
    page = html_path.read_text()
    assert_self_contained(page)
    assert "no saved episode records" in page and "crowdplan evaluate --records" in page
    assert "| orca |" not in md_path.read_text()


def test_report_needs_a_folder_and_an_html_name(tmp_path):
    with pytest.raises(CrowdplanError, match="does not exist"):
        write_report(tmp_path / "missing", tmp_path / "r.html")
    with pytest.raises(CrowdplanError, match=".html"):
        write_report(tmp_path, tmp_path / "r.md")
    with pytest.raises(CrowdplanError, match="not a run folder"):
        write_report(tmp_path, tmp_path / "r.html")


def test_figure_modules_import_matplotlib_only_when_drawing():
    import subprocess
    import sys

    code = (
        "import sys, crowdplan.records, crowdplan.visualization.report, crowdplan.visualization.animation, "
        "crowdplan.visualization.video, "
        "crowdplan.visualization.trajectories, crowdplan.visualization.curves, crowdplan.visualization.scenario; "
        "sys.exit('matplotlib' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_first_case_failing_is_animated_once(records):
    import dataclasses

    from crowdplan.types import Outcome
    from crowdplan.visualization.report import _pick_animated

    recs = [dataclasses.replace(records[0], outcome=Outcome.COLLISION), *records[1:]]
    picks = _pick_animated(recs, 2)
    assert [p.case.index for p in picks] == [0, 1]  # case 0 is also the first failure: the next case, not it again


def test_report_says_how_many_test_cases_ran_and_animates_with_the_runs_actions(tmp_path, tiny_cfg, monkeypatch):
    import dataclasses

    from crowdplan.visualization import video

    cfg = dataclasses.replace(tiny_cfg, sim=dataclasses.replace(tiny_cfg.sim, kinematics="unicycle"))
    root = make_repro(tmp_path / "repro", cfg)
    seen = []
    real = video.save_animation
    monkeypatch.setattr(
        video, "save_animation", lambda rec, path, **kw: seen.append(kw["actions"]) or real(rec, path, **kw)
    )
    html_path, md_path = write_report(root, tmp_path / "report.html", **FAST)
    assert "Each policy ran the same 3 test cases." in html_path.read_text()
    assert "Each policy ran the same 3 test cases." in md_path.read_text()
    assert seen and all(a.relative and abs(a.headings[-1] - cfg.sim.max_turn_rad) < 1e-12 for a in seen)


def test_report_refuses_an_unwritable_output_before_any_work(tmp_path, tiny_cfg):
    root = make_repro(tmp_path / "repro", tiny_cfg)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(CrowdplanError, match="is a file, not a folder"):
        write_report(root, tmp_path / "afile" / "report.html", **FAST)
    assert not (tmp_path / "afile" / "report_files").exists()
