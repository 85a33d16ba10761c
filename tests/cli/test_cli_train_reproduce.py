"""CLI paths of training and reproduce: errors are one line, runs resume, the quick pipeline completes."""

import json
from importlib import resources

import pytest

from crowdplan.cli.main import main
from crowdplan.config import load_config

QUICK = str(resources.files("crowdplan") / "configs" / "quick.toml")


def _err_line(capsys):
    err = capsys.readouterr().err.strip()
    assert err.startswith("crowdplan: error:") and "\n" not in err
    return err


def test_train_refuses_to_reuse_a_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "dvl", "--out", str(out), "--config", QUICK, "--quiet", "--set", "dvl.rl_episodes=2"]
    assert main(args) == 0
    assert main(args) == 2
    assert "--resume" in _err_line(capsys)
    assert main(["train", "dvl", "--resume", str(out), "--quiet"]) == 0
    assert main(args + ["--overwrite"]) == 0


def test_train_errors(tmp_path, capsys):
    assert main(["train", "dvl", "--resume", str(tmp_path / "nope")]) == 2
    assert "cannot resume" in _err_line(capsys)
    assert main(["train", "a2cmp", "--teacher", str(tmp_path), "--out", str(tmp_path / "x"), "--config", QUICK]) == 2
    assert "checkpoint" in _err_line(capsys)
    assert main(["train", "dvl", "--set", "dvl.rl_episode=3", "--out", str(tmp_path / "y")]) == 2
    assert "did you mean 'rl_episodes'" in _err_line(capsys)


def test_evaluate_with_a_foreign_model_is_a_one_line_error(tmp_path, capsys):
    bogus = tmp_path / "model.safetensors"
    bogus.write_bytes(b"not a checkpoint at all")
    assert main(["evaluate", "--policy", "a2cmp", "--model", str(bogus), "--episodes", "1"]) == 2
    assert "corrupt" in _err_line(capsys)


@pytest.mark.slow
def test_quick_reproduce_writes_every_artefact_and_resumes(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--quick", "--out", str(out), "--episodes", "3", "--quiet"]) == 0
    state = json.loads((out / "pipeline.json").read_text())
    assert all(state["stages"][s] == "done" for s in ("dvl", "a2cmp", "a2cmp_noil", "evaluate", "figures", "report"))
    summary = json.loads((out / "eval" / "summary.json").read_text())
    assert set(summary) == {"orca", "straight", "dvl", "a2cmp", "a2cmp_noil", "a2cmp_sampled"}
    assert summary["orca"]["episodes"] == 3
    assert "a2cmp_noil_alongside_dvl" in state["seconds"]  # the ablation trained beside DVL
    assert (out / "a2cmp_noil.log").is_file()
    for f in ("report.html", "report.md", "figures/figure4_training_curves.png", "eval/table3.md"):
        assert (out / f).is_file(), f
    # finished stages are skipped on resume
    assert main(["reproduce", "--out", str(out), "--resume", "--quiet"]) == 0
    assert main(["reproduce", "--quick", "--out", str(out), "--quiet"]) == 2
    assert "--resume" in _err_line(capsys)


@pytest.mark.slow
def test_serial_reproduce_trains_the_ablation_in_process(tmp_path):
    from crowdplan import pipeline as reproduce

    out = tmp_path / "serial"
    cfg = load_config(QUICK)
    pipe = reproduce.Pipeline(cfg, out, episodes=2, progress=False, parallel=False)
    for stage in ("figures", "report"):  # only the training stages matter here
        setattr(pipe, f"_stage_{stage}", lambda: None)
    pipe._stage_evaluate = lambda: None
    pipe.run()
    state = json.loads((out / "pipeline.json").read_text())
    assert state["stages"]["a2cmp_noil"] == "done" and "a2cmp_noil_alongside_dvl" not in state["seconds"]
    assert reproduce.run_status(out / "a2cmp_noil") == "done"
