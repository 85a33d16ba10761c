"""The leaderboard page: written from per-policy results, baselines first, stale pages and mixed suites caught."""

import copy
import json
from pathlib import Path

import pytest

from crowdplan.cli.main import main
from crowdplan.evaluation.leaderboard import LeaderboardError, leaderboard_markdown, load_results

DOCS = Path(__file__).resolve().parents[2] / "docs"


def result(policy, success, mean):
    cell = {
        "scene": "circle",
        "humans": 5,
        "models": "orca",
        "robot_visible": False,
        "success_rate": success,
        "success_ci95": [success - 0.1, success + 0.05],
    }
    means = dict.fromkeys(
        ["collision_rate", "timeout_rate", "obstacle_collision_rate", "min_separation_m", "intrusion_share"], 0.0
    )
    return {
        "policy": policy,
        "suite": "crowdplan-suite-v1",
        "episodes_per_cell": 4,
        "cells": {"circle-orca-5-invisible": cell},
        "means": {**means, "success_rate": mean, "path_irregularity_rad": None},
        "seconds": 12.0,
    }


def write(folder, *results):
    folder.mkdir(exist_ok=True)
    for r in results:
        (folder / f"{r['policy']}.json").write_text(json.dumps(r))


def test_baselines_come_first_and_every_number_comes_from_the_files(tmp_path):
    write(tmp_path, result("zzz", 0.9, 0.9), result("dvl", 0.5, 0.55), result("straight", 0.25, 0.125))
    results = load_results(tmp_path)
    assert [r["policy"] for r in results] == ["straight", "dvl", "zzz"]
    text = leaderboard_markdown(results)
    assert "| straight | **0.125** |" in text and "| dvl | **0.550** |" in text
    assert "| circle-orca-5-invisible | circle | 5 | orca | no | 0.25<br>[0.15, 0.30] | 0.50<br>[0.40, 0.55] |" in text
    assert "–" in text  # a null mean is shown as not measured


def test_results_of_different_suites_or_case_counts_are_refused(tmp_path):
    other = result("orca", 0.5, 0.5)
    other["episodes_per_cell"] = 8
    write(tmp_path, result("dvl", 0.5, 0.5), other)
    with pytest.raises(LeaderboardError, match="different suites, case counts or cell sets"):
        load_results(tmp_path)
    with pytest.raises(LeaderboardError, match="no benchmark results"):
        load_results(tmp_path / "missing")


def test_variants_of_the_suite_are_kept_apart_and_named(tmp_path):
    unicycle = result("orca", 0.5, 0.5)
    unicycle["variant"] = ['sim.kinematics="unicycle"']
    write(tmp_path, result("dvl", 0.5, 0.5), unicycle)
    named = r"different settings \(the suite as defined; sim.kinematics=\"unicycle\"\); keep each"
    with pytest.raises(LeaderboardError, match=named):
        load_results(tmp_path)
    other = result("dvl", 0.5, 0.5)
    other["variant"] = unicycle["variant"]
    write(tmp_path, other)
    text = leaderboard_markdown(load_results(tmp_path), "docs/data/v", "docs/v.md")
    assert '--set sim.kinematics="unicycle" --out docs/data/v`' in text
    assert '**A variant of the suite:** every cell runs with `sim.kinematics="unicycle"`.' in text


def test_cli_writes_and_checks_the_page(tmp_path, capsys):
    write(tmp_path / "suite", result("dvl", 0.5, 0.5))
    page = tmp_path / "board.md"
    assert main(["benchmark", "--table", str(tmp_path / "suite"), "--md", str(page)]) == 0
    assert main(["benchmark", "--table", str(tmp_path / "suite"), "--md", str(page), "--check"]) == 0
    changed = copy.deepcopy(result("dvl", 0.5, 0.75))
    write(tmp_path / "suite", changed)
    assert main(["benchmark", "--table", str(tmp_path / "suite"), "--md", str(page), "--check"]) == 2
    (tmp_path / "suite" / "bad.json").write_text("{}")
    assert main(["benchmark", "--table", str(tmp_path / "suite")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("crowdplan: error: ") for line in err)


@pytest.mark.parametrize(
    "data, page",
    [
        ("suite", "benchmark.md"),
        ("robust", "robust-recipes.md"),
        ("suite-unicycle", "benchmark-unicycle.md"),
        ("sarl-schedule", "sarl-schedule.md"),
    ],
)
def test_the_published_leaderboards_are_up_to_date(data, page):
    source = f"docs/data/{data}"
    expected = leaderboard_markdown(load_results(DOCS / "data" / data), source, f"docs/{page}")
    assert (DOCS / page).read_text() == expected


def test_seed_results_are_one_row_with_their_spread_and_fill_the_readme_block(tmp_path):
    from crowdplan.evaluation.leaderboard import README_BEGIN, README_END, fill_readme

    write(tmp_path, result("orca", 0.5, 0.5), result("robust-s0", 0.9, 0.8), result("robust-s2", 0.7, 0.6))
    results = load_results(tmp_path)
    assert [r["policy"] for r in results] == ["orca", "robust"]
    text = leaderboard_markdown(results)
    assert "| robust | **0.700 ± 0.141** |" in text  # mean and sample std of 0.8 and 0.6
    assert "| 0.80 ± 0.14<br>(2 seeds) |" in text
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{README_BEGIN}\nold\n{README_END}\nrest\n")
    filled = fill_readme(readme.read_text(), results)
    assert filled.startswith("intro\n" + README_BEGIN) and filled.endswith(README_END + "\nrest\n")
    assert "| robust | 2 | **0.700 ± 0.141** |" in filled and "old" not in filled
    page = tmp_path / "board.md"
    args = ["benchmark", "--table", str(tmp_path), "--md", str(page), "--readme", str(readme)]
    assert main(args) == 0 and readme.read_text() == filled
    assert main([*args, "--check"]) == 0
    readme.write_text(f"{README_BEGIN}\nstale\n{README_END}\n")
    assert main([*args, "--check"]) == 2
    write(tmp_path, result("robust", 0.5, 0.5))
    with pytest.raises(LeaderboardError, match="both a single result and seed results"):
        load_results(tmp_path)


def test_the_readme_means_are_up_to_date():
    from crowdplan.evaluation.leaderboard import fill_readme

    readme = DOCS.parent / "README.md"
    assert readme.read_text() == fill_readme(readme.read_text(), load_results(DOCS / "data" / "suite"))
