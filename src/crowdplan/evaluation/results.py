"""Results tables for the docs, built from summary JSON files so that no number is typed by hand.

A table spec (``docs/data/tables.json``) names, for each row and column, the summary files behind the
cell: ``crowdplan evaluate --json`` output (``measured/``), or a recorded result whose run folder was
not kept (``notes/``, marked in the table). Several files in one cell are seeds: the cell shows
their mean, with the sample standard deviation where there are two or more.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.table import PAPER_TABLE3

RATES = ("success_rate", "collision_rate", "timeout_rate")
# Entries not measured by a command in this repository carry a source; the table marks them.
MARKS = {"notes": "†", "crowdnav": "‡"}
LEGEND = {
    "notes": "recorded when the run was made; its run folder was not kept, so no command here rebuilds the file",
    "crowdnav": "CrowdNav's own code measured on this machine (docs/crowdnav-reference.md)",
}
BEGIN, END = "<!-- results:{} -->", "<!-- /results:{} -->"


class ResultsError(CrowdplanError):
    """A table spec or a summary file is missing or malformed."""


@dataclass(frozen=True)
class Cell:
    """The aggregate of one table cell: per-key means and standard deviations over its files."""

    n: int
    mean: dict[str, float]
    std: dict[str, float]
    marks: str


def missing_files(spec: dict, data_dir: Path) -> list[str]:
    """Summary files the spec names that do not exist (their cells read "not measured")."""
    refs = [r for t in spec["tables"] for row in t["rows"] for refs in row["cells"].values() for r in refs]
    return sorted({r for r in refs if not (data_dir / f"{r}.json").is_file()})


def load_entry(data_dir: Path, ref: str) -> dict:
    path = data_dir / f"{ref}.json"
    if not path.is_file():
        raise ResultsError(f"summary file {str(path)!r} is missing; run scripts/measure-results or fix the spec")
    try:
        entry = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ResultsError(f"summary file {str(path)!r} is not JSON ({err.msg}); rewrite it") from None
    missing = [k for k in (*RATES, "nav_time_s") if k not in entry]
    if missing:
        raise ResultsError(f"summary file {str(path)!r} lacks {', '.join(missing)}")
    return entry


def aggregate(entries: list[dict]) -> Cell:
    """Mean and sample standard deviation (n - 1) of each metric; NaN or None times are skipped."""
    mean, std = {}, {}
    for key in (*RATES, "nav_time_s"):
        vals = [float(e[key]) for e in entries if e.get(key) is not None and math.isfinite(float(e[key]))]
        mean[key] = sum(vals) / len(vals) if vals else math.nan
        std[key] = math.sqrt(sum((v - mean[key]) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else math.nan
    sources = sorted({e["source"] for e in entries if e.get("source", "measured") != "measured"})
    return Cell(len(entries), mean, std, "".join(MARKS.get(s, "*") for s in sources))


def _num(x: float, digits: int) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def _with_std(cell: Cell, key: str, digits: int) -> str:
    text = _num(cell.mean[key], digits)
    return text if math.isnan(cell.std[key]) else f"{text} ± {cell.std[key]:.{digits}f}"


def _compact(cell: Cell) -> str:
    """success (± sd) / collision / timeout / time s, the leaderboard's form."""
    time_txt = _num(cell.mean["nav_time_s"], 2)
    parts = [_with_std(cell, "success_rate", 3)] + [_num(cell.mean[k], 3) for k in RATES[1:]]
    return " / ".join(parts + [time_txt + (" s" if time_txt != "–" else "")]) + cell.marks


def render_table(spec: dict, data_dir: Path) -> tuple[str, set[str]]:
    """Markdown of one table and the sources it marked."""
    layout = spec.get("layout", "cells")
    columns = spec["columns"]
    used: set[str] = set()
    lines = []
    if layout == "split":
        head = ["policy", "seeds", "success", "collision", "timeout", "time (s)", "paper S / C / T / time"]
    else:
        head = ["policy", "seeds", *columns]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in spec["rows"]:
        cells = {}
        for col in columns:
            refs = row["cells"].get(col, [])
            if layout != "split" and not all((data_dir / f"{r}.json").is_file() for r in refs):
                refs = []  # a cell is measured whole or not at all: no mean over the seeds that happen to exist
            entries = [load_entry(data_dir, r) for r in refs]
            used |= {e["source"] for e in entries if e.get("source", "measured") != "measured"}
            cells[col] = aggregate(entries) if entries else None
        seeds = row.get("seeds") or str(max((c.n for c in cells.values() if c), default=0) or "–")
        if layout == "split":
            c = cells[columns[0]]
            assert c is not None, f"row {row['label']!r} has no summary file"
            paper = PAPER_TABLE3.get(row.get("paper", ""))
            paper_txt = " / ".join(f"{v:.2f}" if i < 3 else f"{v:.1f}" for i, v in enumerate(paper)) if paper else "–"
            vals = [_with_std(c, k, 3) for k in RATES] + [_with_std(c, "nav_time_s", 2)]
            lines.append("| " + " | ".join([row["label"] + c.marks, seeds, *vals, paper_txt]) + " |")
        else:
            vals = [_compact(c) if c else "not measured" for c in cells.values()]
            lines.append("| " + " | ".join([row["label"], seeds, *vals]) + " |")
    return "\n".join(lines), used


def legend(sources: set[str]) -> str:
    return "\n".join(f"{MARKS.get(s, '*')} {LEGEND.get(s, s)}." for s in sorted(sources))


def load_spec(data_dir: Path) -> dict:
    path = data_dir / "tables.json"
    if not path.is_file():
        raise ResultsError(f"no table spec at {str(path)!r}; pass --data with the folder that holds tables.json")
    return json.loads(path.read_text())


def results_markdown(spec: dict, data_dir: Path) -> str:
    """The whole of docs/results.md."""
    out = [spec["title"], "", spec["intro"], ""]
    for table in spec["tables"]:
        body, used = render_table(table, data_dir)
        out += [f"## {table['title']}", "", table["about"], "", body, ""]
        if used:
            out += [legend(used), ""]
        refs = [r for row in table["rows"] for refs in row["cells"].values() for r in refs]
        entries = [load_entry(data_dir, r) for r in refs if (data_dir / f"{r}.json").is_file()]
        commands = sorted(
            {e["command"] for e in entries if e.get("source", "measured") == "measured" and e.get("command")}
        )
        if commands:
            out += ["Commands behind the measured cells:", ""] + [f"- `{c}`" for c in commands] + [""]
    return "\n".join(out).rstrip() + "\n"


def fill_markers(text: str, spec: dict, data_dir: Path) -> str:
    """Replace every ``<!-- results:ID -->`` ... ``<!-- /results:ID -->`` block with table ID."""
    for table in spec["tables"]:
        begin, end = BEGIN.format(table["id"]), END.format(table["id"])
        if begin not in text:
            continue
        body, used = render_table(table, data_dir)
        block = begin + "\n" + body + ("\n\n" + legend(used) if used else "") + "\n" + end
        start = text.index(begin)
        stop = text.index(end, start) + len(end) if end in text[start:] else start + len(begin)
        text = text[:start] + block + text[stop:]
    return text
