"""Sweeps on a local two-CPU Ray instance: the serial results bit for bit, and a killed worker resumed by a retry."""

import json
import os
import signal
import threading
import time

import pytest

from crowdplan.distributed.spec import load_sweep
from crowdplan.distributed.sweep import run_sweep
from crowdplan.training.checkpoint import CheckpointError, load_checkpoint

from .helpers import assert_same_checkpoints, assert_same_results, without_timing, write_spec

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    """One Ray start for the module (it takes seconds); shut down so no process outlives the tests."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="WARNING")
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_two_workers_give_the_serial_weights_and_metrics(local_ray, serial_sweep, tmp_path):
    spec_file, serial_out = serial_sweep
    out = tmp_path / "ray"
    result = run_sweep(load_sweep(spec_file), out)
    assert_same_checkpoints(serial_out, out)
    assert_same_results(serial_out, out)
    assert (out / "results.md").read_text().splitlines()[:4] == (serial_out / "results.md").read_text().splitlines()[:4]
    assert result["results_md"] == str(out / "results.md")
    state = json.loads((out / "sweep.json").read_text())
    train = state["tasks"]["base/seed1/train_a2cmp"]
    assert train["status"] == "done" and train["seconds"] > 0
    assert {"crowdplan", "torch", "numpy", "pyrvo", "ray", "host", "git_commit"} <= set(train["provenance"])
    assert train["provenance"]["ray"] == ray.__version__
    assert train["pid"] != os.getpid()  # it ran in a worker, not in this process


KILL = """
config = "quick"
seeds = [0]
retries = 2
set = ["sim.n_humans=2", "dvl.rl_episodes=40", "dvl.checkpoint_every=2", "dvl.validation_every=10"]

[evaluate]
policies = ["dvl"]
episodes = 2
"""


def _episode(last) -> int:
    try:
        return load_checkpoint(last)[1]["episode"]
    except CheckpointError:
        return -1


@pytest.mark.slow
def test_a_killed_worker_is_retried_and_resumes_from_the_last_checkpoint(local_ray, tmp_path):
    spec = load_sweep(write_spec(tmp_path, KILL))
    run_sweep(spec, tmp_path / "straight", serial=True)

    out = tmp_path / "killed"
    errors = []
    driver = threading.Thread(target=lambda: _run(spec, out, errors))
    driver.start()
    note, last = out / "base/seed0/tasks/train_dvl.json", out / "base/seed0/dvl/checkpoints/last.safetensors"
    deadline = time.monotonic() + 240
    while not (note.is_file() and last.is_file() and _episode(last) >= 2):
        assert time.monotonic() < deadline and driver.is_alive(), "training never reached its first RL checkpoint"
        time.sleep(0.05)
    pid = json.loads(note.read_text())["pid"]
    os.kill(pid, signal.SIGKILL)
    driver.join(timeout=300)
    assert not driver.is_alive() and not errors, errors

    result = json.loads((out / "sweep.json").read_text())["tasks"]["base/seed0/train_dvl"]["result"]
    assert result["attempt"] == 2  # Ray ran it again
    assert result["resumed_from_episode"] >= 2  # from the checkpoint, not from scratch
    assert json.loads(note.read_text())["pid"] != pid
    assert_same_checkpoints(tmp_path / "straight", out)
    assert_same_results(tmp_path / "straight", out)


def _run(spec, out, errors):
    try:
        run_sweep(spec, out)
    except Exception as err:  # reported by the test thread
        errors.append(err)


# The tiny budgets of helpers.TINY on top of --quick, as `reproduce --seeds 0,1 --quick --set ...` writes them.
REPRODUCE_SET = ["sim.n_humans=2", "dvl.il_epochs=10", "dvl.rl_episodes=10", "a2cmp.rl_episodes=6"]


@pytest.mark.slow
def test_reproduce_seeds_on_ray_gives_the_serial_weights_and_metrics(local_ray, tmp_path):
    from crowdplan.cli.reproduce import quick_overrides
    from crowdplan.distributed.reproduce import plan, run_seeds, sweep_text

    # No animations: GIF encoding would dominate the test; the report task still runs.
    text = sweep_text(None, [*quick_overrides(), *REPRODUCE_SET], [0, 1], 3, (0, 2))
    serial_out, out = tmp_path / "serial" / "out", tmp_path / "ray" / "out"  # one name: the table's label
    for folder, serial in ((serial_out, True), (out, False)):
        spec, resume = plan(folder, text, [0, 1], resume=False, overwrite=False)
        run_seeds(spec, folder, resume, overwrite=False, serial=serial)
    assert_same_checkpoints(serial_out, out)
    assert_same_results(serial_out, out)
    for seed in (0, 1):
        assert sorted(json.loads((out / f"seed{seed}/eval/summary.json").read_text())) == [
            "a2cmp",
            "a2cmp_noil",
            "a2cmp_sampled",
            "dvl",
            "orca",
            "straight",
        ]
        assert (out / f"seed{seed}/report.html").is_file() and (out / f"seed{seed}/eval/records_a2cmp.npz").is_file()
        # what a one-seed reproduce writes beside the report (all but its pipeline.json)
        for name in ("eval/table3.md", "figures/figure4_training_curves.png", "figures/convergence.json"):
            assert (out / f"seed{seed}" / name).is_file(), name
        first = [json.loads((x / f"seed{seed}/eval/summary_100.json").read_text()) for x in (serial_out, out)]
        assert without_timing(first[0]) == without_timing(first[1]) and first[0]["dvl"]["episodes"] == 3
    seeds = [json.loads((x / "seeds.json").read_text()) for x in (serial_out, out)]
    assert without_timing(seeds[0]) == without_timing(seeds[1]) and seeds[0]["dvl"]["success_rate"]["n"] == 2
    tasks = json.loads((out / "sweep.json").read_text())["tasks"]
    assert tasks["seed1/train_a2cmp"]["pid"] != os.getpid()  # the seeds ran in Ray workers
