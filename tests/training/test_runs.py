"""Run folders: only crowdplan's own folders are replaced, one writer at a time, kills leave nothing stuck."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.training.dvl import DVLTrainer
from crowdplan.training.logs import LogError, MetricsWriter, read_jsonl
from crowdplan.training.runs import LOCK, MARKER, RunDirError, open_run, prepare_run_dir

TINY = [
    "dvl.il_episodes=4",
    "dvl.il_epochs=1",
    "dvl.rl_episodes=4",
    "dvl.batches_per_episode=2",
    "dvl.validation_every=2",
    "dvl.validation_cases=2",
    "dvl.checkpoint_every=2",
    "dvl.memory_capacity=500",
    "sim.n_humans=2",
]
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _victim(tmp_path):
    victim = tmp_path / "victim"
    (victim / "sub").mkdir(parents=True)
    (victim / "important.txt").write_text("a week of notes")
    return victim


@pytest.mark.parametrize("kind", ["train", "reproduce"])
def test_overwrite_refuses_a_folder_crowdplan_did_not_create(tmp_path, kind):
    victim = _victim(tmp_path)
    with pytest.raises(RunDirError, match="not a crowdplan run folder"):
        open_run(victim, kind, resume=False, overwrite=True)
    assert (victim / "important.txt").read_text() == "a week of notes" and (victim / "sub").is_dir()


def test_overwrite_refuses_a_crowdplan_run_holding_a_users_file(tmp_path):
    cfg = load_config(overrides=TINY)
    run = tmp_path / "run"
    DVLTrainer(cfg, run, progress=False).train()
    (run / "checkpoints" / "mine.txt").write_text("keep me")
    with pytest.raises(RunDirError, match=r"did not write \(checkpoints/mine.txt\)"):
        DVLTrainer(cfg, run, overwrite=True, progress=False)
    assert (run / "checkpoints" / "mine.txt").is_file() and (run / "checkpoints" / "best.safetensors").is_file()
    (run / "checkpoints" / "mine.txt").unlink()
    DVLTrainer(cfg, run, overwrite=True, progress=False).release()  # its own files only: replaced
    assert not (run / "checkpoints").exists() and (run / MARKER).is_file()


def test_a_folder_of_the_other_kind_is_refused(tmp_path):
    open_run(tmp_path / "r", "reproduce", resume=False, overwrite=False).release()
    (tmp_path / "r" / "pipeline.json").write_text("{}")
    with pytest.raises(RunDirError, match="reproduce folder, not a train folder"):
        open_run(tmp_path / "r", "train", resume=False, overwrite=True)
    with pytest.raises(CrowdplanError, match="is a file"):
        open_run(tmp_path / "r" / "pipeline.json", "train", resume=False, overwrite=False)


def test_a_run_folder_from_before_the_marker_is_still_recognised(tmp_path):
    cfg = load_config(overrides=TINY)
    run = tmp_path / "old"
    prepare_run_dir(run, cfg, "dvl", resume=False, overwrite=False).release()
    (run / MARKER).unlink()
    (run / LOCK).unlink()
    open_run(run, "train", resume=True, overwrite=False).release()
    open_run(run, "train", resume=False, overwrite=True).release()
    assert not (run / "run.json").exists()


def test_one_writer_per_folder_in_this_process(tmp_path):
    cfg = load_config(overrides=TINY)
    held = prepare_run_dir(tmp_path / "run", cfg, "dvl", resume=False, overwrite=False)
    with pytest.raises(RunDirError, match=rf"in use by another crowdplan process \(pid {os.getpid()}\)"):
        prepare_run_dir(tmp_path / "run", cfg, "dvl", resume=True, overwrite=False)
    with pytest.raises(RunDirError, match="in use"):
        prepare_run_dir(tmp_path / "run", cfg, "dvl", resume=False, overwrite=True)
    held.release()
    prepare_run_dir(tmp_path / "run", cfg, "dvl", resume=True, overwrite=False).release()


def test_the_lock_of_a_killed_writer_is_free_at_once(tmp_path):
    """A second process holds the folder; while it lives a resume is refused; SIGKILL frees the folder."""
    code = textwrap.dedent(
        f"""
        import sys, time
        from crowdplan.training.runs import open_run
        held = open_run({str(tmp_path / "run")!r}, "train", resume=False, overwrite=False)
        print("held", flush=True)
        time.sleep(60)
        """
    )
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "held"
        with pytest.raises(RunDirError, match=f"pid {proc.pid}"):
            open_run(tmp_path / "run", "train", resume=True, overwrite=False)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    open_run(tmp_path / "run", "train", resume=True, overwrite=False).release()


class _Stop(Exception):
    pass


def test_a_start_that_fails_before_its_first_checkpoint_does_not_block_the_rerun(tmp_path, monkeypatch):
    cfg = load_config(overrides=TINY)
    trainer = DVLTrainer(cfg, tmp_path / "run", progress=False)
    monkeypatch.setattr(trainer, "imitation", lambda: (_ for _ in ()).throw(_Stop()))
    with pytest.raises(_Stop):
        trainer.train()
    assert (tmp_path / "run" / "run.json").is_file()
    DVLTrainer(cfg, tmp_path / "run", progress=False).train()  # no --overwrite needed: nothing was kept


def test_resume_cleans_stale_tmp_files_and_says_when_there_is_no_checkpoint(tmp_path, capsys):
    cfg = load_config(overrides=TINY)
    run = tmp_path / "run"
    prepare_run_dir(run, cfg, "dvl", resume=False, overwrite=False).release()
    (run / "checkpoints").mkdir()
    stale = run / "checkpoints" / "last.safetensors.x1y2.tmp"
    stale.write_bytes(b"half a checkpoint")
    trainer = DVLTrainer(cfg, run, resume=True, progress=False)
    assert not stale.exists()
    assert "no checkpoints/last.safetensors" in capsys.readouterr().err
    trainer.release()


def _kill_at(trainer, episode):
    original = trainer.optimise

    def optimise(*args):
        if trainer.episode + 1 == episode:
            raise _Stop
        return original(*args)

    trainer.optimise = optimise


def test_elapsed_time_accumulates_over_resumes(tmp_path, monkeypatch):
    """A fake clock: 1 s per reading. The checkpoint must carry the time trained so far, not 0."""
    from crowdplan.training import loop
    from crowdplan.training.checkpoint import load_checkpoint

    ticks = iter(range(10**6))
    monkeypatch.setattr(loop.time, "perf_counter", lambda: float(next(ticks)))
    cfg = load_config(overrides=TINY)
    killed = DVLTrainer(cfg, tmp_path / "run", progress=False)
    _kill_at(killed, 3)
    with pytest.raises(_Stop):
        killed.train()
    _, meta = load_checkpoint(tmp_path / "run" / "checkpoints" / "last.safetensors")
    before = meta["elapsed_s"]
    assert meta["episode"] == 2 and before > 0
    DVLTrainer(cfg, tmp_path / "run", resume=True, progress=False).train()
    _, meta = load_checkpoint(tmp_path / "run" / "checkpoints" / "last.safetensors")
    assert meta["elapsed_s"] > before


def test_metrics_log_tolerates_a_torn_last_line_and_refuses_damage_elsewhere(tmp_path):
    log = tmp_path / "metrics.jsonl"
    log.write_text('{"episode": 1}\n{"episode": 2}\n{"epis')
    MetricsWriter(log, keep_until_episode=2).close()
    assert [r["episode"] for r in read_jsonl(log)] == [1, 2]
    log.write_text('{"episode": 1}\nnot json\n{"episode": 2}\n')
    with pytest.raises(LogError, match="line 2 is damaged"):
        MetricsWriter(log, keep_until_episode=2)
    log.write_text('{"episode": 1}\n{"episode": 2}\n{"episode": 2}\n')
    with pytest.raises(LogError, match="duplicated or out of order"):
        MetricsWriter(log, keep_until_episode=5)


def test_a_resume_with_a_damaged_metrics_line_is_a_one_line_cli_error(tmp_path, capsys):
    from crowdplan.cli.main import main

    run = tmp_path / "run"
    assert main(["train", "dvl", "--out", str(run), "--quiet", *sum((["--set", s] for s in TINY), [])]) == 0
    good = (run / "metrics.jsonl").read_text()
    (run / "metrics.jsonl").write_text(good + '{"episode": 5, "rew')  # torn by a kill: dropped
    assert main(["train", "dvl", "--resume", str(run), "--quiet"]) == 0
    assert (run / "metrics.jsonl").read_text() == good
    (run / "metrics.jsonl").write_text("garbage\n" + good)
    assert main(["train", "dvl", "--resume", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("crowdplan: error:") and "line 1 is damaged" in err


def test_concurrent_cli_trainings_on_one_folder_leave_one_writer(tmp_path):
    """Two `crowdplan train` on the same --out at once: exactly one trains, the other gets one line."""
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "crowdplan.cli.main", "train", "dvl", "--out", str(run), "--quiet"]
    cmd += sum((["--set", s] for s in TINY), [])
    env = {**os.environ, "PYTHONPATH": SRC}
    procs = [subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env)]
    time.sleep(0.05)
    procs.append(subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env))
    results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    codes = sorted(rc for rc, _ in results)
    errors = [e.strip() for rc, e in results if rc == 2]
    assert codes == [0, 2], results
    assert len(errors[0].splitlines()) == 1 and errors[0].startswith("crowdplan: error:")
    assert [r["episode"] for r in read_jsonl(run / "metrics.jsonl")] == [1, 2, 3, 4]
    info = json.loads((run / "run.json").read_text())
    assert info["algo"] == "dvl"
