"""Faults in ``crowdplan reproduce``: kill the parent or the ablation child at random moments, resume, and
get bit for bit what an uninterrupted run gets; no orphan outlives its parent; no second writer starts."""

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from safetensors.torch import load_file

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc to find the child")

SRC = str(Path(__file__).resolve().parents[2] / "src")
ENV = {**os.environ, "PYTHONPATH": SRC, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
TINY = [
    "dvl.il_episodes=6",
    "dvl.rl_episodes=8",
    "dvl.batches_per_episode=2",
    "dvl.validation_every=4",
    "dvl.validation_cases=2",
    "dvl.checkpoint_every=2",
    "a2cmp.il_episodes=4",
    "a2cmp.rl_episodes=8",
    "a2cmp.validation_every=4",
    "a2cmp.validation_cases=2",
    "a2cmp.checkpoint_every=2",
    "sim.n_humans=3",
]

# The pipeline up to its evaluation (figures and report add nothing a kill could break), in a child process;
# errors end as the CLI ends them: one line, exit 2.
SCRIPT = textwrap.dedent(
    """
    import sys
    from importlib import resources
    from crowdplan.config import load_config
    from crowdplan.errors import CrowdplanError
    from crowdplan.pipeline import Pipeline
    out, resume, overrides = sys.argv[1], sys.argv[2] == "1", sys.argv[3:]
    cfg = load_config(resources.files("crowdplan") / "configs" / "quick.toml", overrides)
    try:
        pipe = Pipeline(cfg, out, resume=resume, episodes=1, progress=False)
        pipe._stage_figures = pipe._stage_report = lambda: None
        pipe.run()
    except CrowdplanError as err:
        print(f"crowdplan: error: {err}", file=sys.stderr)
        sys.exit(2)
    """
)


def _start(out: Path, resume: bool, extra=()) -> subprocess.Popen:
    cmd = [sys.executable, "-c", SCRIPT, str(out), "1" if resume else "0", *TINY, *extra]
    return subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _wait_gone(pid: int, timeout_s: float = 15.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


def _kill_later(proc: subprocess.Popen, delay_s: float, target: str, out: Path) -> int | None:
    """SIGKILL the parent ``delay_s`` after its ablation child appears, or the child ``delay_s`` after it
    begins training; returns the child pid.

    The parent's exit status says what happened: -SIGKILL (killed), 2 (its child was killed:
    a one-line error), 0 (the kill came too late: the run had finished).
    """
    end = time.monotonic() + 60
    child = None
    while time.monotonic() < end and proc.poll() is None and not child:
        child = next(iter(_children(proc.pid)), None)
        time.sleep(0.02)
    if target == "child":
        while time.monotonic() < end and child and _alive(child) and not (out / "a2cmp_noil" / "run.json").is_file():
            time.sleep(0.02)
    time.sleep(delay_s)
    if proc.poll() is None:
        os.kill(child if target == "child" and child else proc.pid, signal.SIGKILL)
    proc.wait(timeout=120)
    return child


def _finish(out: Path) -> None:
    proc = _start(out, resume=True)
    assert proc.wait(timeout=180) == 0, proc.stderr.read()


def _assert_same(a: Path, b: Path) -> None:
    for run in ("dvl", "a2cmp", "a2cmp_noil"):
        for ck in ("last", "best"):
            ta, tb = (
                load_file(str(a / run / "checkpoints" / f"{ck}.safetensors")),
                load_file(str(b / run / "checkpoints" / f"{ck}.safetensors")),
            )
            assert ta.keys() == tb.keys()
            for k in ta:
                assert (ta[k] == tb[k]).all(), f"{run}/{ck}: {k}"
        for log in ("metrics.jsonl", "validation.jsonl"):
            assert (a / run / log).read_text() == (b / run / log).read_text(), f"{run}/{log}"
        assert not list((b / run / "checkpoints").glob("*.tmp"))
    sa, sb = (json.loads((p / "eval" / "summary.json").read_text()) for p in (a, b))
    for s in (*sa.values(), *sb.values()):
        s.pop("decision_time_ms")
    assert sa == sb


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults") / "straight"
    proc = _start(out, resume=False)
    assert proc.wait(timeout=180) == 0, proc.stderr.read()
    return out


def test_killed_parent_takes_its_child_along_and_the_resume_is_bit_identical(tmp_path, uninterrupted):
    out = tmp_path / "killed"
    proc = _start(out, resume=False)
    # Within 1.5 s of the child's start: an idle machine finishes the quick pipeline in a few seconds.
    child = _kill_later(proc, random.Random(15).uniform(0.2, 1.5), "parent", out)
    assert proc.returncode == -signal.SIGKILL, "the kill came after the run finished: nothing was tested"
    assert child is not None and _wait_gone(child), "the ablation child outlived its killed parent"
    _finish(out)
    _assert_same(uninterrupted, out)


def test_a_resume_beside_a_live_writer_is_refused(tmp_path):
    out = tmp_path / "busy"
    first = _start(out, resume=False)
    try:
        end = time.monotonic() + 60
        while not (out / "pipeline.json").is_file() and time.monotonic() < end:
            time.sleep(0.05)
        second = _start(out, resume=True)
        assert second.wait(timeout=60) == 2
        err = second.stderr.read().strip()
        assert err.startswith("crowdplan: error:") and "in use" in err and len(err.splitlines()) == 1
    finally:
        first.kill()
        first.wait()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_the_ablation_child_dies_with_its_parent(tmp_path, sig):
    """A long ablation (it would train for minutes) must end within seconds of its parent's death."""
    proc = _start(tmp_path / "long", resume=False, extra=["a2cmp.rl_episodes=100000", "dvl.rl_episodes=100000"])
    child = None
    try:
        end = time.monotonic() + 60
        while child is None and time.monotonic() < end:
            child = next(iter(_children(proc.pid)), None)
            time.sleep(0.02)
        assert child is not None
        time.sleep(3.0)  # let it get into training
        assert _alive(child)
        proc.send_signal(sig)
        proc.wait(timeout=30)
        assert _wait_gone(child), "orphan"
    finally:
        for pid in (proc.pid, child):
            if pid and _alive(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.slow
@pytest.mark.parametrize("trial", [0, *(pytest.param(t, marks=pytest.mark.long) for t in (1, 2, 3))])
def test_random_kills_of_parent_and_child_resume_bit_identically(tmp_path, uninterrupted, trial):
    rng = random.Random(100 + trial)
    out = tmp_path / "killed"
    proc = _start(out, resume=False)
    _kill_later(proc, rng.uniform(0.2, 1.5), "parent", out)  # early enough for an idle machine
    assert proc.returncode == -signal.SIGKILL, "the first kill came after the run finished: nothing was tested"
    for _ in range(2):  # kill the resumes too, the parent or the child, at another moment
        proc = _start(out, resume=True)
        target = rng.choice(["parent", "child"])
        _kill_later(proc, rng.uniform(0.0, 1.0) if target == "child" else rng.uniform(0.5, 4.0), target, out)
        assert proc.returncode in (-signal.SIGKILL, 2, 0)
    _finish(out)
    _assert_same(uninterrupted, out)
