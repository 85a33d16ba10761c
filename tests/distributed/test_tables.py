"""A sweep's summary files feed `crowdplan results`: the docs tables come from the sweep, no number typed."""

import json
import shutil
import tomllib
from pathlib import Path

from crowdplan.cli.main import main
from crowdplan.distributed.graph import build_graph
from crowdplan.distributed.spec import load_sweep
from crowdplan.distributed.tasks import execute

ROOT = Path(__file__).resolve().parents[2]


def _table(fallback: str) -> dict:
    """A Table 3 of the tiny sweep: each trained row names the sweep's files, and a hand file until they exist."""
    rows = []
    for label, policy in (("ORCA", "orca"), ("DVL", "dvl"), ("A2CMP", "a2cmp")):
        seeds = [0] if policy == "orca" else [0, 1]
        rows.append(
            {
                "label": label,
                "cells": {"5": [fallback]},
                "sweep_cells": {"5": [f"sweeps/tiny/{policy}-s{s}" for s in seeds]},
            }
        )
    rows.append({"label": "paper row", "cells": {"5": [fallback]}})
    sweep = {"pending": "Not swept yet.", "about": "From the sweep."}
    return {
        "id": "t3",
        "title": "T3",
        "about": "Listed files.",
        "layout": "split",
        "columns": ["5"],
        "sweep": sweep,
        "rows": rows,
    }


def _rows(md: str) -> dict[str, list[str]]:
    return {c[0]: c[1:] for c in ([x.strip() for x in line.strip("|").split("|")] for line in md.splitlines()[2:])}


def test_a_sweeps_summary_files_build_the_table(serial_sweep, tmp_path, capsys):
    spec_file, serial_out = serial_sweep
    data = tmp_path / "data"
    (data / "measured").mkdir(parents=True)
    hand = {"success_rate": 0.5, "collision_rate": 0.5, "timeout_rate": 0.0, "nav_time_s": 9.0}
    (data / "measured" / "hand.json").write_text(json.dumps(hand))
    (data / "tables.json").write_text(json.dumps({"title": "# R", "intro": "i", "tables": [_table("measured/hand")]}))
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- results:t3 -->\n<!-- /results:t3 -->\n")
    args = ["results", "--data", str(data), "--out", str(tmp_path / "results.md"), "--readme", str(readme)]
    assert main(args) == 0
    before = (tmp_path / "results.md").read_text()
    assert "Listed files. Not swept yet." in before and "| DVL | 1 | 0.500 |" in before

    # The sweep's last task, with `summaries` set, on a copy of the tiny sweep's folder.
    (tmp_path / "s.toml").write_text('summaries = "data/sweeps/tiny"\n' + spec_file.read_text())
    spec = load_sweep(tmp_path / "s.toml")
    root = tmp_path / "sweep"
    shutil.copytree(serial_out, root, ignore=shutil.ignore_patterns("checkpoints"))
    aggregate = next(n for n in build_graph(spec, root) if n.kind == "aggregate")
    out = execute("aggregate", aggregate.payload)["result"]
    assert len(out["summaries"]) == 2 * 3  # two seeds x three policies, one file each
    entry = json.loads((data / "sweeps" / "tiny" / "dvl-s1.json").read_text())
    assert (
        entry["seed"] == 1 and entry["episodes"] == 4 and entry["command"] == f"crowdplan sweep {tmp_path / 's.toml'}"
    )

    assert main(args) == 0
    after = (tmp_path / "results.md").read_text()
    assert "From the sweep." in after and "Not swept" not in after
    agg = json.loads((root / "results.json").read_text())["results"]["base"]
    rows = _rows(after[after.index("| policy") :].split("\n\n")[0])
    for label, policy in (("DVL", "dvl"), ("A2CMP", "a2cmp")):
        s, t = agg[policy]["success_rate"], agg[policy]["nav_time_s"]
        assert rows[label][0] == "2"  # seeds
        assert rows[label][1] == f"{s['mean']:.3f} ± {s['std']:.3f}"
        assert rows[label][4] == f"{t['mean']:.2f} ± {t['std']:.2f}"
    assert rows["ORCA"][1] == f"{agg['orca']['success_rate']['mean']:.3f}"
    assert rows["paper row"][1] == "0.500"  # a row the sweep does not make keeps its own files
    assert "crowdplan sweep" in after  # the sweep is the command behind the cells
    assert rows["DVL"][1] in readme.read_text()


def test_table3_names_exactly_files_its_sweep_writes():
    spec = load_sweep(ROOT / "examples" / "sweeps" / "table3.toml")
    tables = json.loads((ROOT / "docs" / "data" / "tables.json").read_text())
    table3 = next(t for t in tables["tables"] if t["id"] == "table3")
    assert spec.summaries is not None and table3["sweep"]["file"] == "examples/sweeps/table3.toml"
    folder = spec.summaries.relative_to((ROOT / "docs" / "data").resolve())
    written = {str(folder / f"{p}-s{s}") for p in spec.policies for s in spec.seeds}
    named = [r for row in table3["rows"] for refs in row.get("sweep_cells", {}).values() for r in refs]
    assert named and set(named) <= written
    labels = {row["label"] for row in table3["rows"] if "sweep_cells" in row}
    assert {"ORCA", "DVL", "A2CMP (greedy)", "A2CMP without imitation"} <= labels
    assert tomllib.loads((ROOT / "examples" / "sweeps" / "table3.toml").read_text())["evaluate"]["episodes"] == 500
