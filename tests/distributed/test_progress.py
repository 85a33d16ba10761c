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
    state.tasks.update(d={"status": "done", "kind": "eval_shard", "seconds": 2.0})
    progress.report()  # evaluations say nothing of how long a training takes
    assert lines[-1].endswith("time left unknown until a training finishes")
    state.tasks.update(
        a={"status": "done", "kind": "train", "seconds": 10.0},
        b={"status": "failed", "kind": "train"},
        d={"status": "done", "kind": "eval_shard", "seconds": 2.0},
    )
    progress.report()
    # open: c (train, ready), e (waits on failed b), f (waits on e): 10 + 2 + mean 6 of all kinds = 18 s over
    # 2 CPUs, 9 s; but c alone takes 10 s
    assert lines[-1].startswith("2/6 done, 1 running, 2 waiting, 1 failed;")
    assert lines[-1].endswith("about 10s left")


def test_time_left_uses_same_named_tasks_skips_resumed_ones_and_follows_the_longest_chain():
    def node(name, kind, *deps):
        return Node(name, kind, {}, deps)

    nodes = [
        node("seed0/train_dvl", "train"),
        node("seed0/train_noil", "train"),
        node("seed1/train_dvl", "train"),
        node("seed1/train_noil", "train"),
        node("seed1/train_a2cmp", "train", "seed1/train_dvl"),
        node("seed1/eval_a2cmp_0-99", "eval_shard", "seed1/train_a2cmp"),
        node("seed1/eval_a2cmp_100-199", "eval_shard", "seed1/train_a2cmp"),
    ]
    state = SimpleNamespace(
        tasks={
            "seed0/train_dvl": {"status": "done", "kind": "train", "seconds": 3000.0},
            # found finished by a resume: it took no time and must not pull the means down
            "seed0/train_noil": {"status": "done", "kind": "train", "seconds": 0.1, "result": {"was_done": True}},
            "seed1/train_noil": {"status": "done", "kind": "train", "seconds": 600.0},
            "seed0/eval_a2cmp_0-99": {"status": "done", "kind": "eval_shard", "seconds": 4.0},
        }
    )
    # seed1: dvl 3000 (its own name) -> a2cmp (no finished a2cmp: the train mean, 1800) -> a shard 4 s
    assert Progress(nodes, state, 2, print).time_left(nodes[2:3] + nodes[4:]) == 3000.0 + 1800.0 + 4.0
