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
    gifs = sorted((out / "report_files").glob("*.gif"))  # --quick: one short animation per policy
    assert len(gifs) == len(summary), [g.name for g in gifs]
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


@pytest.mark.parametrize("command", ["train", "reproduce"])
def test_overwrite_never_deletes_a_folder_crowdplan_did_not_create(tmp_path, capsys, command):
    victim = tmp_path / "victim"
    (victim / "sub").mkdir(parents=True)
    (victim / "important.txt").write_text("x")
    args = ["train", "dvl"] if command == "train" else ["reproduce", "--quick"]
    assert main([*args, "--config", QUICK, "--out", str(victim), "--overwrite", "--quiet"]) == 2
    assert "not a crowdplan run folder" in _err_line(capsys)
    assert (victim / "important.txt").read_text() == "x" and (victim / "sub").is_dir()


@pytest.mark.parametrize(
    "flags",
    [["--set", "dvl.rl_episodes=3"], ["--seed", "4"], ["--humans", "7"], ["--config", QUICK], ["--invisible"]],
)
def test_resume_refuses_settings_flags(tmp_path, capsys, flags):
    run = tmp_path / "run"
    assert main(["train", "dvl", "--resume", str(run), *flags]) == 2
    err = _err_line(capsys)
    assert "its own settings" in err and flags[0].split("=")[0] in err
    assert main(["reproduce", "--resume", "--out", str(run), *flags]) == 2
    assert "its own settings" in _err_line(capsys)
    assert main(["reproduce", "--resume", "--out", str(run), "--episodes", "3"]) == 2
    assert "--episodes" in _err_line(capsys)


def test_quick_composes_with_a_config_file_and_evaluates_few_cases(tmp_path, monkeypatch):
    from crowdplan import pipeline as reproduce

    monkeypatch.setattr(reproduce.Pipeline, "run", lambda self: self.out / "report.html")
    mine = tmp_path / "mine.toml"
    mine.write_text("[sim]\nn_humans = 7\n\n[dvl]\nrl_episodes = 5000\n")
    assert main(["reproduce", "--quick", "--config", str(mine), "--out", str(tmp_path / "q"), "--quiet"]) == 0
    cfg = load_config(tmp_path / "q" / "config.toml")
    quick = load_config(QUICK)
    assert cfg.sim.n_humans == 7  # the file's setting
    assert cfg.dvl.rl_episodes == quick.dvl.rl_episodes and cfg.a2cmp.il_episodes == quick.a2cmp.il_episodes
    assert json.loads((tmp_path / "q" / "pipeline.json").read_text())["episodes"] == quick.eval.episodes <= 20
    args = ["reproduce", "--quick", "--episodes", "3", "--set", "dvl.rl_episodes=4", "--out", str(tmp_path / "e")]
    assert main([*args, "--quiet"]) == 0
    assert json.loads((tmp_path / "e" / "pipeline.json").read_text())["episodes"] == 3
    assert load_config(tmp_path / "e" / "config.toml").dvl.rl_episodes == 4  # --set wins over --quick


@pytest.mark.parametrize(
    "args",
    [
        ["--seeds", "0,x"],
        ["--seeds", "1,1"],
        ["--seeds", "-1"],
        ["--episodes", "0"],
        ["--episodes", "-5"],
        ["--seed", "-2"],
    ],
)
def test_reproduce_counts_and_seeds_are_checked_by_the_parser(tmp_path, capsys, args):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "--quick", "--out", str(tmp_path / "r"), *args])
    assert exit_.value.code == 2
    _err_line(capsys)
    assert not (tmp_path / "r").exists()
