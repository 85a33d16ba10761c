"""Mean and spread over training seeds: only summaries of the same number of test cases are averaged."""

import json

import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.seeds import aggregate


def _summary(path, episodes, success):
    path.write_text(json.dumps({"dvl": {"episodes": episodes, "success_rate": success, "nav_time_s": 10.0}}))
    return path


def test_aggregate_averages_seeds_of_the_same_test_count(tmp_path):
    files = [_summary(tmp_path / f"s{i}.json", 100, s) for i, s in enumerate((0.9, 1.0))]
    agg = aggregate(files)
    assert agg["dvl"]["success_rate"]["mean"] == pytest.approx(0.95) and agg["dvl"]["success_rate"]["n"] == 2


def test_aggregate_refuses_seeds_evaluated_on_different_numbers_of_cases(tmp_path):
    files = [_summary(tmp_path / "a.json", 500, 0.99), _summary(tmp_path / "b.json", 10, 0.5)]
    with pytest.raises(CrowdplanError, match=r"different numbers of test cases .*500.*10"):
        aggregate(files)
