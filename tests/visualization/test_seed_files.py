"""The pages a seed folder gets beside its report: Table 3 on all cases and on the paper's first 100."""

from crowdplan.config import load_config
from crowdplan.evaluation.runner import evaluate
from crowdplan.policies.registry import make_policy
from crowdplan.visualization.seed_files import PAPER_CASES, first_cases, write_table3_pages


def test_table3_pages_hold_all_cases_then_the_first_100(tmp_path):
    cfg = load_config(None, ["sim.n_humans=2"])
    result = evaluate(cfg, make_policy("orca", cfg), 3, "test")
    head = first_cases(result.records, result.summary, cfg)
    assert head["decision_time_ms"] == result.summary["decision_time_ms"] and head["episodes"] == 3 <= PAPER_CASES
    write_table3_pages(tmp_path, {"orca": result.summary}, {"orca": head}, 3)
    text = (tmp_path / "table3.md").read_text()
    assert text.startswith("## Test protocol, 3 cases") and "## First 100 test cases" in text
    assert text.count("| orca |") == 2 and (tmp_path / "summary_100.json").is_file()
