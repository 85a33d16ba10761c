"""Running a sweep: its tasks on Ray (or one after another here), the state file, progress and resume.

The driver is the only writer of ``sweep.json``: after every finished task it
records the task's status, result, wall time, host and versions. ``--resume``
skips tasks recorded as done and submits the rest; a training task that was cut
off resumes its run from the last checkpoint. Ray retries a task whose worker
died (``retries`` in the sweep file) and the retry continues the same way.
"""

from __future__ import annotations

import contextlib
import json
import re
import time
import traceback
from collections.abc import Callable
from pathlib import Path

from crowdplan.distributed.graph import Node, build_graph, write_run_configs
from crowdplan.distributed.ray_env import provenance, ray_session
from crowdplan.distributed.spec import SweepSpec
from crowdplan.distributed.tasks import execute
from crowdplan.errors import CrowdplanError


class SweepError(CrowdplanError):
    """A sweep folder cannot be used as asked, or some of its tasks failed."""


class SweepState:
    """``sweep.json``: the sweep's tasks and what became of them, rewritten atomically."""

    def __init__(self, root: Path, spec: SweepSpec, resume: bool) -> None:
        self.path = root / "sweep.json"
        if resume:
            if not self.path.is_file():
                raise SweepError(f"cannot resume {str(root)!r}: it is not a sweep folder (no sweep.json)")
            stored = root / "sweep.toml"
            if not stored.is_file() or stored.read_text() != spec.text:
                raise SweepError(
                    f"the sweep file differs from the one {str(root)!r} was started with; "
                    "resume with that file (a copy is in sweep.toml) or start a new --out"
                )
            try:
                self.doc = json.loads(self.path.read_text())
            except json.JSONDecodeError:
                self.doc = None
            if not isinstance(self.doc, dict) or not {"tasks", "drivers"} <= self.doc.keys():
                raise SweepError(
                    f"{str(self.path)!r} is damaged; start the sweep again in a new --out (finished run folders "
                    "can be aggregated with `crowdplan aggregate`)"
                )
        elif root.exists() and any(root.iterdir()):
            raise SweepError(
                f"sweep folder {str(root)!r} already exists; pass --resume to continue it or choose another --out"
            )
        else:
            self.doc = {"started": time.strftime("%Y-%m-%dT%H:%M:%S"), "tasks": {}, "drivers": []}
        self.root, self.text = root, spec.text

    def begin(self) -> None:
        """Create the folder (checked in the constructor, written only once Ray is up) and log this driver."""
        self.root.mkdir(parents=True, exist_ok=True)
        (self.root / "sweep.toml").write_text(self.text)
        self.doc["drivers"].append({"started": time.strftime("%Y-%m-%dT%H:%M:%S"), **provenance()})
        self.save()

    @property
    def tasks(self) -> dict:
        return self.doc["tasks"]

    def done(self, node_id: str) -> bool:
        return self.tasks.get(node_id, {}).get("status") == "done"

    def record(self, node: Node, status: str, out: dict | None = None, error: str | None = None) -> None:
        entry = {"status": status, "kind": node.kind, **(out or {})}
        if error is not None:
            entry["error"] = error
        self.tasks[node.id] = entry
        self.save()

    def save(self) -> None:
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.doc, indent=2) + "\n")
        tmp.replace(self.path)


class Progress:
    """Tasks done, running and failed, and a rough time left.

    Each open task is expected to take the mean time of finished tasks of the same
    name (``train_dvl``, ``eval_a2cmp`` over its shards, in any seed), else of the same
    kind, else of all. Tasks a resume found already finished took no time and do not
    count. Time left is the larger of the open work spread over the CPUs and the
    longest chain of open tasks (a DVL that the A2CMP after it waits for). A training
    is never guessed from evaluations, which take seconds where it takes hours: until
    one has finished, an open training leaves the time unknown.
    """

    def __init__(self, nodes: list[Node], state: SweepState, slots: int, say: Callable[[str], None]) -> None:
        self.nodes, self.state, self.slots, self.say = nodes, state, max(slots, 1), say
        self.t0 = time.perf_counter()

    def report(self) -> None:
        tasks = self.state.tasks
        status = {n.id: tasks.get(n.id, {}).get("status") for n in self.nodes}
        done = sum(s == "done" for s in status.values())
        failed = sum(s in ("failed", "skipped") for s in status.values())
        open_ = [n for n in self.nodes if status[n.id] is None]
        ready = [n for n in open_ if all(status[d] == "done" for d in n.deps)]
        running = min(len(ready), self.slots)
        left = self.time_left(open_)
        trains_open = any(n.kind == "train" for n in open_)
        until = "a training" if trains_open and any(t.get("status") == "done" for t in tasks.values()) else "a task"
        eta = f"time left unknown until {until} finishes" if left is None else f"about {_duration(left)} left"
        self.say(
            f"{done}/{len(self.nodes)} done, {running} running, {len(open_) - running} waiting, {failed} failed; "
            f"{_duration(time.perf_counter() - self.t0)} elapsed, {eta}"
        )

    def time_left(self, open_: list[Node]) -> float | None:
        by_name: dict[str, list[float]] = {}
        by_kind: dict[str, list[float]] = {}
        for node_id, entry in self.state.tasks.items():
            ran = entry.get("status") == "done" and "seconds" in entry
            if ran and not (entry.get("result") or {}).get("was_done"):
                by_name.setdefault(_task_name(node_id), []).append(entry["seconds"])
                by_kind.setdefault(entry["kind"], []).append(entry["seconds"])
        every = [s for v in by_kind.values() for s in v]
        if not every or any(n.kind == "train" and "train" not in by_kind for n in open_):
            return None

        def expected(n: Node) -> float:
            return _mean(by_name.get(_task_name(n.id)) or by_kind.get(n.kind) or every)

        chain: dict[str, float] = {}  # open tasks come after the tasks they wait for (build_graph's order)
        for n in open_:
            chain[n.id] = expected(n) + max((chain.get(d, 0.0) for d in n.deps), default=0.0)
        return max(sum(expected(n) for n in open_) / self.slots, max(chain.values(), default=0.0))


def _task_name(node_id: str) -> str:
    """A task's id without its variant and seed folders or its shard's case range: ``eval_dvl``."""
    return re.sub(r"_\d+-\d+$", "", node_id.rsplit("/", 1)[-1])


def _mean(values: list[float]) -> float:
    return sum(values) / len(values)


def _duration(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}m{s:02d}s" if m else f"{s}s"


def _first_line(err: BaseException) -> str:
    cause = getattr(err, "cause", None) or err  # Ray wraps a task's exception; report the task's own message
    text = str(cause).strip().splitlines()
    return f"{type(cause).__name__}: {text[0] if text else ''}"


def _failure(err: BaseException) -> dict:
    """What sweep.json keeps of a failure: the one-line message, and the traceback of anything unexpected."""
    out = {"error": _first_line(err)}
    if not isinstance(getattr(err, "cause", None) or err, CrowdplanError):
        out["traceback"] = "".join(traceback.format_exception(err))[-4000:]
    return out


def run_sweep(
    spec: SweepSpec,
    root: str | Path,
    resume: bool = False,
    serial: bool = False,
    address: str | None = None,
    num_cpus: int | None = None,
    say: Callable[[str], None] | None = None,
) -> dict:
    """Run every unfinished task of the sweep; returns the result of the aggregate task."""
    root = Path(root).resolve()  # workers need not share the driver's working directory
    state = SweepState(root, spec, resume)  # folder checks first: no Ray start for a sweep that cannot run
    nodes = build_graph(spec, root)
    say = say or (lambda _msg: None)
    with contextlib.nullcontext() if serial else ray_session(address, num_cpus) as ray:
        state.begin()
        write_run_configs(spec, root)
        skipped = [n.id for n in nodes if state.done(n.id)]
        if skipped:
            say(f"{len(skipped)} of {len(nodes)} tasks finished earlier; skipping them")
        if ray is None:
            _run_serial(nodes, state, Progress(nodes, state, 1, say))
        else:
            slots = int(ray.cluster_resources().get("CPU", 1))
            say(f"Ray: {slots} CPUs on {len(ray.nodes())} node(s)")
            _run_ray(ray, nodes, state, Progress(nodes, state, slots, say), spec.retries)
    bad = [(n.id, state.tasks[n.id]) for n in nodes if state.tasks.get(n.id, {}).get("status") != "done"]
    if bad:
        first_id, first = bad[0]
        raise SweepError(
            f"{len(bad)} of {len(nodes)} tasks did not finish (first: {first_id}: {first.get('error')}); "
            f"see {root / 'sweep.json'}, fix the cause and rerun with --resume"
        )
    return state.tasks["aggregate"]["result"]


def _run_serial(nodes: list[Node], state: SweepState, progress: Progress) -> None:
    """The same task bodies one after another in this process: the reference the parallel runs must equal."""
    for node in nodes:
        if state.done(node.id):
            continue
        if any(not state.done(d) for d in node.deps):
            state.record(node, "skipped", error="a task it depends on failed")
            continue
        try:
            out = execute(node.kind, node.payload, *(state.tasks[d] for d in node.deps))
        except Exception as err:  # recorded like a failed Ray task, so the other tasks still run
            state.record(node, "failed", _failure(err))
        else:
            state.record(node, "done", out)
        progress.report()


def _run_ray(ray, nodes: list[Node], state: SweepState, progress: Progress, retries: int) -> None:
    """Submit every unfinished task with its dependencies as ObjectRefs; record each as it finishes."""
    remote = ray.remote(execute)
    refs: dict[str, object] = {}
    for node in nodes:
        if state.done(node.id):
            continue
        args = [refs[d] if d in refs else state.tasks[d] for d in node.deps]
        opts = {"num_cpus": 1, "max_retries": retries, "name": node.id}
        refs[node.id] = remote.options(**opts).remote(node.kind, node.payload, *args)
    pending = {ref: node_id for node_id, ref in refs.items()}
    by_id = {n.id: n for n in nodes}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=30.0)
        for ref in ready:
            node = by_id[pending.pop(ref)]
            try:
                out = ray.get(ref)
            except Exception as err:  # a task's exception, or its worker lost after every retry
                failed_dep = any(state.tasks.get(d, {}).get("status") in ("failed", "skipped") for d in node.deps)
                if failed_dep:
                    state.record(node, "skipped", error="a task it depends on failed")
                else:
                    state.record(node, "failed", _failure(err))
            else:
                state.record(node, "done", out)
        progress.report()
