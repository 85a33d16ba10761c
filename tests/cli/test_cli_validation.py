"""Bad command-line input: one ``crowdplan: error:`` line and exit status 2, checked before any work starts."""

import json

import pytest

from crowdplan.cli import main as cli_main
from crowdplan.cli.main import main


def run_cli(argv, capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse exits for usage errors (and --help)
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(argv, capsys, fragment: str) -> str:
    code, out, err = run_cli(argv, capsys)
    assert code == 2, (argv, out, err)
    assert err.startswith("crowdplan: error: ") and err.count("\n") == 1, err
    assert fragment in err, err
    return err


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["evaluate", "--episodes", "0"], "--episodes: expected a positive integer, got 0"),
        (["evaluate", "--episodes", "-5"], "--episodes: expected a positive integer, got -5"),
        (["evaluate", "--episodes", "1e3"], "--episodes: expected a positive integer"),
        (["evaluate", "--batch", "0"], "--batch: expected a positive integer"),
        (["evaluate", "--humans", "-1"], "--humans: expected a non-negative integer"),
        (["render", "--case", "-1", "--out", "x.png"], "--case: expected a non-negative integer"),
        (["render", "--cases", "0,-1", "--out", "x.png"], "--cases '0,-1'"),
        (["render", "--dpi", "100000", "--out", "x.png"], "--dpi: expected a resolution"),
        (["render", "--fps", "nan", "--animate", "x.gif"], "--fps: expected a positive finite number"),
        (["render", "--overlay", "heat", "--out", "x.png"], "--overlay: invalid choice"),
        (["report", "x", "--max-frames", "1"], "--max-frames: expected an integer of at least 2"),
        (["plot", "x", "--tolerance", "inf"], "--tolerance"),
        (["demo", "--episodes", "0"], "--episodes: expected a positive integer"),
        (["train", "a2cmp", "--init", "runs/x", "--workers", "2"], "--workers spreads A2CMP's demonstrations"),
        (["train", "a2cmp", "--no-il", "--workers", "2"], "this run collects none; drop --workers"),
        (["train", "a2cmp", "--workers", "0"], "--workers: expected a positive integer"),
        (["evaluate", "--no-such-flag"], "unrecognized arguments"),
        (["no-such-command"], "invalid choice"),
        (["evaluate", "--set", "dvl.il_episodes=0"], "dvl.il_episodes: DVL first learns V"),
        (["evaluate", "--set", "sim.human_v_pref=Infinity"], "sim.human_v_pref: inf is not a valid value"),
        (["evaluate", "--set", "sim.time_step_s=1e-6"], "sim.time_step_s: 1e-06 is outside the supported range"),
    ],
)
def test_bad_arguments_give_one_line(argv, fragment, capsys):
    assert_one_line_error(argv, capsys, fragment)


@pytest.mark.parametrize("algo", ["dvl", "a2cmp"])
def test_training_with_no_demonstrations_stops_before_making_the_run_folder(algo, tmp_path, capsys):
    out = tmp_path / "run"
    err = assert_one_line_error(
        ["train", algo, "--out", str(out), "--set", f"{algo}.il_episodes=0"], capsys, "at least 1"
    )
    assert f"{algo}.il_episodes: " in err and not out.exists()


def test_render_out_with_an_unknown_extension_lists_the_supported_ones(capsys):
    assert_one_line_error(["render", "--out", "x.xyz"], capsys, "'.xyz'; use one of .png, .pdf, .svg")
    assert_one_line_error(["render", "--animate", "x.avi"], capsys, "use one of .gif, .mp4")


def test_a_binary_config_file(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_bytes(bytes(range(256)))
    assert_one_line_error(["evaluate", "--config", str(path)], capsys, "is not UTF-8 text")


@pytest.mark.parametrize("flag", ["--csv", "--records"])
def test_output_paths_are_checked_before_the_evaluation_runs(tmp_path, capsys, monkeypatch, flag):
    import crowdplan.evaluation.runner as runner

    monkeypatch.setattr(runner, "evaluate", lambda *a, **k: pytest.fail("the evaluation ran before the path check"))
    (tmp_path / "afile").write_text("keep")
    name = "e.csv" if flag == "--csv" else "r.npz"
    assert_one_line_error(["evaluate", flag, str(tmp_path / "afile" / name)], capsys, "is a file, not a folder")
    assert_one_line_error(["evaluate", flag, str(tmp_path)], capsys, "is a folder")
    assert (tmp_path / "afile").read_text() == "keep"


def test_render_checks_its_outputs_before_running_a_policy(tmp_path, capsys, monkeypatch):
    import crowdplan.rollout as rollout

    monkeypatch.setattr(rollout, "run_episodes", lambda *a, **k: pytest.fail("episodes ran before the path check"))
    (tmp_path / "afile").write_text("x")
    assert_one_line_error(["render", "--out", str(tmp_path / "afile" / "f.png")], capsys, "is a file, not a folder")
    assert_one_line_error(["render", "--out", "f.png", "--save-records", str(tmp_path)], capsys, "is a folder")


def test_a_missing_parent_folder_is_created_when_writing(tmp_path, capsys):
    path = tmp_path / "new" / "deeper" / "e.csv"
    code, _out, err = run_cli(["evaluate", "--episodes", "1", "--humans", "1", "--csv", str(path)], capsys)
    assert code == 0, err
    assert path.is_file()


def test_json_is_strict_when_no_episode_succeeds(capsys):
    code, out, err = run_cli(["evaluate", "--episodes", "2", "--json", "--set", "sim.time_limit_s=0.5"], capsys)
    assert code == 0, err
    assert "NaN" not in out
    summary = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert summary["success_rate"] == 0.0 and summary["nav_time_s"] is None and summary["path_length_m"] is None


@pytest.mark.parametrize(
    "error",
    [OSError(28, "No space left on device", "out.csv"), PermissionError(13, "Permission denied", "/x")],
)
def test_os_errors_mid_run_become_one_line(monkeypatch, capsys, error):
    import crowdplan.cli.evaluate as cmd

    def fail(_args):
        raise error

    monkeypatch.setattr(cmd, "run", fail)
    err = assert_one_line_error(["evaluate"], capsys, error.strerror)
    assert error.filename in err


def test_a_safetensors_write_error_becomes_one_line(monkeypatch, capsys):
    from safetensors import SafetensorError

    import crowdplan.cli.evaluate as cmd

    def fail(_args):
        raise SafetensorError("Error while serializing: IoError(No space left on device)")

    monkeypatch.setattr(cmd, "run", fail)
    assert_one_line_error(["evaluate"], capsys, "SafetensorError: Error while serializing")


def test_programming_errors_still_raise(monkeypatch):
    import crowdplan.cli.evaluate as cmd

    def bug(_args):
        raise TypeError("a real bug")

    monkeypatch.setattr(cmd, "run", bug)
    with pytest.raises(TypeError, match="a real bug"):
        main(["evaluate"])
    assert cli_main.COMMANDS  # the module under test is the console script's
