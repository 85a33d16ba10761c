"""Sharded evaluation: case ranges tile the evaluation and the merged rows and records equal one process's."""

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.evaluation.metrics import episode_row
from crowdplan.evaluation.runner import evaluate
from crowdplan.evaluation.shards import PolicySpec, ShardError, check_shardable, merge_shards, run_shard, shard_ranges


def test_shard_ranges_tile_the_cases():
    assert shard_ranges(0, 10, 3) == [(0, 4), (4, 3), (7, 3)]
    assert shard_ranges(5, 2, 4) == [(5, 1), (6, 1)]  # never an empty shard
    assert shard_ranges(0, 7, 1) == [(0, 7)]
    for args, message in [((-1, 3, 1), "--start"), ((0, 0, 1), "at least one case"), ((0, 3, 0), "--workers")]:
        with pytest.raises(ShardError, match=message):
            shard_ranges(*args)


@pytest.mark.parametrize("name", ["orca", "dvl", "a2cmp"])
def test_merged_shards_equal_a_single_process_run(name):
    cfg = load_config(overrides=["sim.time_limit_s=6.0"])  # short episodes: DVL lookahead is slow
    spec = PolicySpec(name)
    whole = evaluate(cfg, spec.build(cfg), 3, "test")
    shards = [run_shard(cfg, spec, "test", s, c, keep_records=True) for s, c in shard_ranges(0, 3, 2)[::-1]]
    summary, rows, records = merge_shards(shards, "test")
    assert rows == [episode_row(r, cfg.reward, cfg.sim.discomfort_dist_m) for r in whole.records]
    timing = ("decision_time_ms",)
    assert {k: v for k, v in summary.items() if k not in timing} == {
        k: v for k, v in whole.summary.items() if k not in timing
    }
    assert summary["decision_time_ms"] > 0
    for a, b in zip(records, whole.records, strict=True):
        assert a.case == b.case and a.outcome == b.outcome
        for field in ("robot", "humans", "velocities", "action_index", "rewards"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_start_offset_runs_those_cases():
    cfg = load_config(overrides=["sim.time_limit_s=4.0"])
    part = evaluate(cfg, PolicySpec("orca").build(cfg), 2, "test", start=3)
    assert [r.case.index for r in part.records] == [3, 4]
    whole = evaluate(cfg, PolicySpec("orca").build(cfg), 5, "test")
    np.testing.assert_array_equal(part.records[0].robot, whole.records[3].robot)


def test_sampling_policies_and_gaps_are_refused():
    check_shardable(PolicySpec("a2cmp", mode="sample"), 0, 1)
    for start, shards in [(0, 2), (4, 1)]:
        with pytest.raises(ShardError, match="cannot be split"):
            check_shardable(PolicySpec("a2cmp", mode="sample"), start, shards)
    cfg = load_config(overrides=["sim.time_limit_s=4.0"])
    a, b = (run_shard(cfg, PolicySpec("straight"), "test", s, 1) for s in (0, 2))
    with pytest.raises(ShardError, match="do not tile"):
        merge_shards([a, b], "test")


def test_a_portable_spec_names_its_files_by_absolute_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.py").write_text("")
    (tmp_path / "run").mkdir()
    (tmp_path / "model.zip").write_text("")
    spec = PolicySpec("mine.py:make", "run").portable()
    assert spec.name == f"{tmp_path / 'mine.py'}:make" and spec.model == str(tmp_path / "run")
    assert PolicySpec("sb3:model.zip").portable().name == f"sb3:{tmp_path / 'model.zip'}"
    named = PolicySpec("a2cmp", "a2cmp_attention_dense", shield=True)  # shipped names and modules stay names
    assert named.portable() == named and PolicySpec("my_pkg.policies:make").portable().name == "my_pkg.policies:make"
