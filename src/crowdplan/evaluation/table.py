"""Paper Table 3 beside measured results, as plain text or Markdown."""

from __future__ import annotations

import math

# Paper Table 3 (100 test cases, robot visible): success, collision, timeout ("goal missing"), time (s).
PAPER_TABLE3 = {
    "orca": (0.99, 0.00, 0.01, 12.5),
    "dvl": (0.95, 0.02, 0.03, 10.4),
    "a2cmp": (0.96, 0.02, 0.02, 10.2),
}


def _fmt(x: float, digits: int = 2) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def table3(summaries: dict[str, dict], markdown: bool = False) -> str:
    """Rows of measured results with the paper's numbers beside them."""
    head = ["policy", "success", "95% CI", "collision", "timeout", "time (s)", "decision (ms)", "paper S/C/T/time"]
    rows = []
    for name, s in summaries.items():
        lo, hi = s["success_ci95"]
        paper = PAPER_TABLE3.get(name.split("-")[0].split(" ")[0].lower())
        paper_txt = "/".join(_fmt(v, 1 if i == 3 else 2) for i, v in enumerate(paper)) if paper else "-"
        rows.append(
            [
                name,
                _fmt(s["success_rate"]),
                f"{lo:.2f}-{hi:.2f}",
                _fmt(s["collision_rate"]),
                _fmt(s["timeout_rate"]),
                _fmt(s["nav_time_s"]),
                _fmt(s.get("decision_time_ms", math.nan), 3),
                paper_txt,
            ]
        )
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(head[i]), *(len(r[i]) for r in rows)) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), fmt.format(*("-" * w for w in widths))] + [fmt.format(*r) for r in rows])
