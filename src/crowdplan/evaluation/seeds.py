"""Mean and spread of evaluation summaries over training seeds."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from crowdplan.errors import CrowdplanError

KEYS = ("success_rate", "collision_rate", "timeout_rate", "nav_time_s", "decision_time_ms")


def aggregate(summary_files: list[Path]) -> dict[str, dict[str, dict[str, float]]]:
    """{policy: {metric: {"mean", "std", "min", "max", "n"}}} over several eval/summary.json files.

    Seeds evaluated on different numbers of test cases are refused: their rates are
    not estimates of the same thing with the same precision (and a short run hides).
    """
    per_policy: dict[str, dict[str, list[float]]] = {}
    counts: dict[str, dict[str, object]] = {}
    for f in summary_files:
        try:
            summary = json.loads(Path(f).read_text())
        except (OSError, json.JSONDecodeError, UnicodeDecodeError):
            raise CrowdplanError(f"cannot read evaluation summary {str(f)!r}; rerun that seed's evaluation") from None
        if not isinstance(summary, dict):
            raise CrowdplanError(f"{str(f)!r} is not an evaluation summary (a JSON object per policy)")
        for policy, s in summary.items():
            counts.setdefault(policy, {})[str(f)] = s.get("episodes") if isinstance(s, dict) else None
    for policy, by_file in counts.items():
        if len(set(by_file.values())) > 1:
            shown = ", ".join(f"{f}: {n}" for f, n in by_file.items())
            raise CrowdplanError(
                f"the seeds evaluated {policy} on different numbers of test cases ({shown}); "
                "evaluate every seed with the same --episodes"
            )
    for f in summary_files:
        for policy, s in json.loads(Path(f).read_text()).items():
            for k in KEYS:
                v = s.get(k)
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    per_policy.setdefault(policy, {}).setdefault(k, []).append(float(v))
    return {
        p: {
            k: {
                "mean": float(np.mean(v)),
                "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
                "min": float(np.min(v)),
                "max": float(np.max(v)),
                "n": len(v),
            }
            for k, v in m.items()
        }
        for p, m in per_policy.items()
    }


def _cell(m: dict, k: str, d: int = 3) -> str:
    if k not in m:
        return "-"
    s = m[k]
    return f"{s['mean']:.{d}f} ± {s['std']:.{d}f} ({s['min']:.{d}f}-{s['max']:.{d}f})"


def seeds_table(agg: dict, markdown: bool = True) -> str:
    """One row per policy: mean ± std (min-max) of each metric over seeds."""
    head = ["policy", "seeds", "success", "collision", "timeout", "time (s)", "decision (ms)"]
    rows = []
    for p, m in agg.items():
        n = max(v["n"] for v in m.values())
        rows.append(
            [
                p,
                str(n),
                _cell(m, "success_rate"),
                _cell(m, "collision_rate"),
                _cell(m, "timeout_rate"),
                _cell(m, "nav_time_s", 2),
                _cell(m, "decision_time_ms", 3),
            ]
        )
    if markdown:
        return "\n".join(
            ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]
        )
    return "\n".join("  ".join(r) for r in [head, *rows])
