"""The progress line: done, running (ready tasks up to the CPUs), waiting, failed, and time left."""

from types import SimpleNamespace

from crowdplan.distributed.graph import Node
from crowdplan.distributed.sweep import Progress


def test_progress_counts_and_time_left():
    nodes = [
        Node("a", "train", {}),
        Node("b", "train", {}),
        Node("c", "train", {}),
        Node("d", "eval_shard", {}, ("a",)),
        Node("e", "eval_shard", {}, ("b",)),
        Node("f", "merge", {}, ("d", "e")),
    ]
    lines = []
    state = SimpleNamespace(tasks={})
    progress = Progress(nodes, state, 2, lines.append)
    progress.report()
    assert lines[-1].startswith("0/6 done, 2 running, 4 waiting, 0 failed;")
    assert lines[-1].endswith("time left unknown until a task finishes")
    state.tasks.update(
        a={"status": "done", "kind": "train", "seconds": 10.0},
        b={"status": "failed", "kind": "train"},
        d={"status": "done", "kind": "eval_shard", "seconds": 2.0},
    )
    progress.report()
    # open: c (train, ready), e (waits on failed b), f (waits on e): 10 + 2 + mean 6 of all kinds, over 2 CPUs
    assert lines[-1].startswith("2/6 done, 1 running, 2 waiting, 1 failed;")
    assert lines[-1].endswith("about 9s left")
