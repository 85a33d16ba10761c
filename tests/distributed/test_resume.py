"""A killed driver: `crowdplan sweep --resume` skips the finished tasks and ends with the uninterrupted results."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import crowdplan
from crowdplan.cli.main import main

from .helpers import assert_same_checkpoints, assert_same_results, write_spec


def _exit_status(argv):
    """main()'s return value, or the status of argparse's exit for a malformed argument."""
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def _err_line(capsys):
    err = capsys.readouterr().err.strip()
    assert err.startswith("crowdplan: error:") and "\n" not in err
    return err


@pytest.mark.slow
def test_killed_driver_resumes_and_skips_finished_tasks(serial_sweep, tmp_path, capsys):
    spec_file, reference = serial_sweep
    out = tmp_path / "out"
    src = str(Path(crowdplan.__file__).parents[1])
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [
        sys.executable,
        "-m",
        "crowdplan.cli.main",
        "sweep",
        str(spec_file),
        "--out",
        str(out),
        "--serial",
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    state_file = out / "sweep.json"
    deadline = time.monotonic() + 240
    try:
        while True:
            tasks = json.loads(state_file.read_text())["tasks"] if state_file.is_file() else {}
            if tasks.get("base/seed0/train_dvl", {}).get("status") == "done":
                break
            assert proc.poll() is None and time.monotonic() < deadline, "the driver ended before DVL finished"
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finished = {k for k, v in json.loads(state_file.read_text())["tasks"].items() if v["status"] == "done"}
    assert "aggregate" not in finished

    assert main(["sweep", str(spec_file), "--out", str(out), "--serial", "--quiet"]) == 2
    assert "--resume" in _err_line(capsys)
    assert main(["sweep", str(spec_file), "--out", str(out), "--serial", "--resume"]) == 0
    assert f"{len(finished)} of " in capsys.readouterr().out
    notes = json.loads((out / "base/seed0/tasks/train_dvl.json").read_text())
    assert notes["attempts"] == 1  # finished before the kill: not run again
    state = json.loads(state_file.read_text())
    assert len(state["drivers"]) == 2 and all(v["status"] == "done" for v in state["tasks"].values())
    assert_same_checkpoints(reference, out)
    assert_same_results(reference, out)


def test_resume_refuses_a_changed_sweep_file_and_a_foreign_folder(serial_sweep, tmp_path, capsys):
    spec_file, reference = serial_sweep
    changed = write_spec(tmp_path, spec_file.read_text().replace("episodes = 4", "episodes = 5"), "changed.toml")
    assert main(["sweep", str(changed), "--out", str(reference), "--serial", "--resume"]) == 2
    assert "differs from the one" in _err_line(capsys)
    (tmp_path / "other").mkdir()
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "other"), "--serial", "--resume"]) == 2
    assert "no sweep.json" in _err_line(capsys)
    (tmp_path / "other" / "sweep.toml").write_text(spec_file.read_text())
    for damaged in ("{not json", "[]", '{"tasks": {}}'):
        (tmp_path / "other" / "sweep.json").write_text(damaged)
        assert main(["sweep", str(spec_file), "--out", str(tmp_path / "other"), "--serial", "--resume"]) == 2
        assert "is damaged" in _err_line(capsys)


def test_without_ray_the_sweep_is_a_one_line_error_naming_the_extra(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    spec_file = write_spec(tmp_path)
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out")]) == 2
    assert "crowdplan[ray]" in _err_line(capsys)
    assert not (tmp_path / "out").exists()
    assert main(["evaluate", "--episodes", "2", "--workers", "2"]) == 2
    assert "crowdplan[ray]" in _err_line(capsys)


ORCA_ONLY = """
seeds = [0, 1]
[evaluate]
policies = ["orca"]
episodes = 2
"""


def test_a_sweep_with_nothing_to_train_and_a_relative_out(tmp_path, monkeypatch, capsys):
    spec_file = write_spec(tmp_path, ORCA_ONLY, "orca.toml")
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "orca.toml", "--serial"]) == 0  # default --out runs/orca
    out = capsys.readouterr().out
    assert "| base | orca | 2 |" in out and "[sweep] 5/5 done, 0 running, 0 waiting, 0 failed" in out
    state = json.loads((tmp_path / "runs/orca/sweep.json").read_text())
    assert set(state["tasks"]) == {
        "base/seed0/eval_orca_0-1",
        "base/seed1/eval_orca_0-1",
        "base/seed0/merge",
        "base/seed1/merge",
        "aggregate",
    }
    # paths handed to tasks are absolute: workers on other nodes do not share this working directory
    assert Path(state["tasks"]["aggregate"]["result"]["results_md"]).is_absolute()
    assert spec_file.is_file()


def test_bad_arguments_are_one_line_errors(tmp_path, capsys):
    spec_file = write_spec(tmp_path, ORCA_ONLY, "orca.toml")
    out = str(tmp_path / "out")
    for extra, message in [
        (["--cpus", "0"], "argument --cpus: expected a positive integer, got 0"),
        (["--serial", "--address", "auto"], "--serial runs in this process"),
        (["--address", "auto", "--cpus", "2"], "a cluster at --address"),
        (["--address", "127.0.0.1:1"], "no Ray head answers at '127.0.0.1:1'"),
        (["--address", "head:port"], "HOST:PORT"),
    ]:
        assert _exit_status(["sweep", str(spec_file), "--out", out, "--quiet", *extra]) == 2
        assert message in _err_line(capsys)
    assert main(["sweep", str(tmp_path / "nope.toml"), "--serial"]) == 2
    assert "does not exist" in _err_line(capsys)
