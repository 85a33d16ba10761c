"""Results over seeds: hand-computed mean, std and bootstrap interval; mixed case counts refused."""

import json
import math

import pytest

from crowdplan.cli.main import main
from crowdplan.evaluation.aggregate import AggregateError, aggregate, bootstrap_ci, write_results


def _summary(success, episodes=10, phase="test", nav=10.0):
    return {
        "episodes": episodes,
        "phase": phase,
        "success_rate": success,
        "collision_rate": 1 - success,
        "timeout_rate": 0.0,
        "nav_time_s": nav,
        "mean_return": success / 2,
        "decision_time_ms": 1.0,
    }


def test_bootstrap_interval():
    assert bootstrap_ci([0.7]) == (0.7, 0.7)
    lo, hi = bootstrap_ci([0.0, 1.0])  # resampled means are 0, 0.5 or 1 with odds 1:2:1
    assert (lo, hi) == (0.0, 1.0)
    lo, hi = bootstrap_ci(list(range(100)))
    assert 43 < lo < 49.5 < hi < 56  # about mean ± 1.96 * 29 / 10
    assert bootstrap_ci([1.0, 2.0, 4.0]) == bootstrap_ci([1.0, 2.0, 4.0])  # fixed seed: the same table every time
    assert all(math.isnan(x) for x in bootstrap_ci([]))


def test_mean_std_and_nan_metrics():
    agg = aggregate({"base": {"seed0": {"dvl": _summary(0.8)}, "seed1": {"dvl": _summary(1.0, nav=math.nan)}}})
    s = agg["base"]["dvl"]["success_rate"]
    assert s["mean"] == pytest.approx(0.9) and s["std"] == pytest.approx(math.sqrt(0.02)) and s["n"] == 2
    assert agg["base"]["dvl"]["nav_time_s"]["n"] == 1  # a seed with no success has no navigation time


def test_mixed_case_counts_or_phases_are_refused():
    for other in (_summary(0.9, episodes=100), _summary(0.9, phase="val")):
        with pytest.raises(AggregateError, match="different case sets"):
            aggregate({"a": {"seed0": {"dvl": _summary(0.8)}}, "b": {"seed0": {"dvl": other}}})


def test_tables_from_run_folders_and_the_cli(tmp_path, capsys):
    for variant, seed, success in [("v1", 0, 0.5), ("v1", 1, 0.7), ("v2", 0, 1.0)]:
        ev = tmp_path / "sweep" / variant / f"seed{seed}" / "eval"
        ev.mkdir(parents=True)
        (ev / "summary.json").write_text(json.dumps({"a2cmp": _summary(success)}))
    js, md = write_results([tmp_path / "sweep"], tmp_path / "tables")
    doc = json.loads(js.read_text())
    assert doc["episodes"] == 10 and set(doc["results"]) == {"v1", "v2"}
    assert doc["results"]["v1"]["a2cmp"]["success_rate"]["values"] == [0.5, 0.7]
    assert "| v1 | a2cmp | 2 | 0.600 ± 0.141 [0.500, 0.700] |" in md.read_text()
    assert main(["aggregate", str(tmp_path / "sweep")]) == 0
    assert "| v2 | a2cmp | 1 | 1.000 ± 0.000 [1.000, 1.000] |" in capsys.readouterr().out
    (tmp_path / "sweep" / "v2" / "seed0" / "eval" / "summary.json").write_text(
        json.dumps({"a2cmp": _summary(1.0, episodes=50)})
    )
    assert main(["aggregate", str(tmp_path / "sweep")]) == 2
    err = capsys.readouterr().err
    assert "different case sets" in err and err.count("\n") == 1
    assert main(["aggregate", str(tmp_path / "empty")]) == 2


def test_summary_files_per_policy_and_seed_for_crowdplan_results(tmp_path, capsys):
    from crowdplan.evaluation.results import load_entry

    for variant, seed, nav in [("v1", 0, 9.0), ("v1", 1, math.nan), ("v2", 0, 8.0)]:
        ev = tmp_path / "sweep" / variant / f"seed{seed}" / "eval"
        ev.mkdir(parents=True)
        (ev / "summary.json").write_text(json.dumps({"a2cmp": _summary(0.5, nav=nav), "orca": _summary(1.0)}))
    out = tmp_path / "data" / "sweeps" / "x"
    assert main(["aggregate", str(tmp_path / "sweep"), "--summaries", str(out)]) == 0
    assert "wrote 6 summary files" in capsys.readouterr().out
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.json")) == [
        "v1/a2cmp-s0.json",
        "v1/a2cmp-s1.json",
        "v1/orca-s0.json",
        "v1/orca-s1.json",
        "v2/a2cmp-s0.json",
        "v2/orca-s0.json",
    ]
    entry = load_entry(tmp_path / "data", "sweeps/x/v1/a2cmp-s1")  # the form crowdplan results reads
    assert entry["nav_time_s"] is None and entry["seed"] == 1 and entry["policy"] == "a2cmp"
    assert entry["command"].startswith("crowdplan aggregate ") and entry["episodes"] == 10
    one = tmp_path / "one"
    (one / "seed3" / "eval").mkdir(parents=True)
    (one / "seed3" / "eval" / "summary.json").write_text(json.dumps({"dvl": _summary(0.9)}))
    assert main(["aggregate", str(one), "--summaries", str(tmp_path / "flat")]) == 0
    assert (tmp_path / "flat" / "dvl-s3.json").is_file()  # one variant: no subfolder
    (one / "run" / "eval").mkdir(parents=True)
    (one / "run" / "eval" / "summary.json").write_text(json.dumps({"dvl": _summary(0.9)}))
    assert main(["aggregate", str(one), "--summaries", str(tmp_path / "flat")]) == 2
    assert "not named seed<k>" in capsys.readouterr().err
