"""Docs tables are computed from summary files, and the committed docs match their data."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from crowdplan.cli.main import main
from crowdplan.evaluation.results import (
    ResultsError,
    aggregate,
    fill_markers,
    load_spec,
    missing_files,
    render_table,
    results_markdown,
)

ROOT = Path(__file__).resolve().parents[2]


def _summary(s, c, t, time, **extra):
    return {"success_rate": s, "collision_rate": c, "timeout_rate": t, "nav_time_s": time, **extra}


def _data(tmp_path):
    (tmp_path / "measured").mkdir()
    (tmp_path / "notes").mkdir()
    (tmp_path / "measured" / "a.json").write_text(json.dumps(_summary(0.976, 0.024, 0.0, 10.38, command="crowdplan x")))
    (tmp_path / "notes" / "a1.json").write_text(json.dumps(_summary(0.992, 0.004, 0.004, 10.18, source="notes")))
    (tmp_path / "notes" / "a2.json").write_text(json.dumps(_summary(0.988, 0.012, 0.0, 10.50, source="notes")))
    spec = {
        "title": "# R",
        "intro": "intro",
        "tables": [
            {
                "id": "t3",
                "title": "T3",
                "about": "about",
                "layout": "split",
                "columns": ["5"],
                "rows": [{"label": "DVL", "paper": "dvl", "cells": {"5": ["measured/a", "notes/a1", "notes/a2"]}}],
            },
            {
                "id": "lb",
                "title": "LB",
                "about": "about",
                "columns": ["x", "y"],
                "rows": [{"label": "one", "cells": {"x": ["measured/a"]}}],
            },
        ],
    }
    (tmp_path / "tables.json").write_text(json.dumps(spec))
    return spec


def test_aggregate_is_mean_and_sample_std():
    cell = aggregate(
        [_summary(0.976, 0.024, 0.0, 10.38), _summary(0.992, 0.004, 0.004, 10.18), _summary(0.988, 0.012, 0.0, 10.50)]
    )
    assert cell.n == 3
    assert cell.mean["success_rate"] == pytest.approx(0.98533, abs=1e-5)
    assert cell.std["success_rate"] == pytest.approx(0.008327, abs=1e-5)  # n - 1 in the denominator
    assert cell.mean["nav_time_s"] == pytest.approx(10.3533, abs=1e-4)


def test_time_of_a_policy_that_never_succeeds_is_a_dash(tmp_path):
    _data(tmp_path)
    (tmp_path / "notes" / "a1.json").write_text(json.dumps(_summary(0.0, 0.004, 0.996, None, source="notes")))
    spec = {"columns": ["5"], "rows": [{"label": "noil", "cells": {"5": ["notes/a1"]}}]}
    body, used = render_table(spec, tmp_path)
    assert body.splitlines()[-1] == "| noil | 1 | 0.000 / 0.004 / 0.996 / –† |"
    assert used == {"notes"}


def test_split_table_marks_recorded_entries_and_shows_the_paper(tmp_path):
    spec = _data(tmp_path)
    body, used = render_table(spec["tables"][0], tmp_path)
    row = body.splitlines()[-1]
    assert (
        row == "| DVL† | 3 | 0.985 ± 0.008 | 0.013 ± 0.010 | 0.001 ± 0.002 | 10.35 ± 0.16 | 0.95 / 0.02 / 0.03 / 10.4 |"
    )
    assert used == {"notes"}


def test_markdown_lists_only_measured_commands(tmp_path):
    spec = _data(tmp_path)
    text = results_markdown(spec, tmp_path)
    assert "- `crowdplan x`" in text and "| one | 1 | 0.976 / 0.024 / 0.000 / 10.38 s | not measured |" in text
    assert text.count("† recorded when the run was made") == 1


def test_markers_are_refilled_and_the_rest_kept(tmp_path):
    spec = _data(tmp_path)
    readme = "intro\n<!-- results:lb -->\nold numbers\n<!-- /results:lb -->\nafter\n"
    out = fill_markers(readme, spec, tmp_path)
    assert "old numbers" not in out and out.startswith("intro\n") and out.endswith("after\n")
    assert "| one | 1 | 0.976 / 0.024 / 0.000 / 10.38 s | not measured |" in out
    assert fill_markers(out, spec, tmp_path) == out


def test_missing_summary_file_is_a_clear_error_in_table3_and_not_measured_elsewhere(tmp_path):
    spec = _data(tmp_path)
    (tmp_path / "notes" / "a2.json").unlink()
    with pytest.raises(ResultsError, match="a2.json' is missing"):
        render_table(spec["tables"][0], tmp_path)
    (tmp_path / "measured" / "a.json").unlink()
    assert missing_files(spec, tmp_path) == ["measured/a", "notes/a2"]
    body, _ = render_table(spec["tables"][1], tmp_path)
    assert body.splitlines()[-1] == "| one | – | not measured | not measured |"


def test_cli_writes_then_checks(tmp_path, capsys):
    _data(tmp_path)
    out, readme = tmp_path / "results.md", tmp_path / "README.md"
    readme.write_text("<!-- results:t3 -->\n<!-- /results:t3 -->\n")
    args = ["results", "--data", str(tmp_path), "--out", str(out), "--readme", str(readme)]
    assert main([*args, "--check"]) == 2
    assert "out of date" in capsys.readouterr().err
    assert main(args) == 0 and "| DVL† | 3 |" in readme.read_text() and out.is_file()
    assert main([*args, "--check"]) == 0


def test_committed_docs_match_their_data():
    data = ROOT / "docs" / "data"
    if not (data / "tables.json").is_file():
        pytest.skip("no docs/data in this tree")
    spec = load_spec(data)
    assert (ROOT / "docs" / "results.md").read_text() == results_markdown(spec, data)
    readme = (ROOT / "README.md").read_text()
    assert "<!-- results:table3 -->" in readme and fill_markers(readme, spec, data) == readme
