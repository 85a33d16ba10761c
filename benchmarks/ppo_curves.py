"""Plot PPO-from-scratch learning curves (env steps -> outcome rates on fixed test cases) into one PNG.

Usage::

    python benchmarks/ppo_curves.py --curve "robot_centric, progress" runs/ppo/curve.jsonl \\
        --curve "flat, progress" docs/data/ppo_progress_s0_curve.jsonl --out docs/ppo_curves.png

Each ``--curve LABEL FILE`` is a ``curve.jsonl`` that ``examples/train_ppo_sb3.py --log-dir``
writes (one row per curve point: ``timesteps`` and greedy ``success_rate``/``collision_rate``).
The left panel is success, the right collision; the dotted line is the 0.9 success target.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def read_curve(path: str) -> list[dict]:
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    if not rows:
        raise SystemExit(f"{path}: no curve points; give a curve.jsonl that train_ppo_sb3.py --log-dir wrote")
    return rows


def plot(curves: dict[str, list[dict]], out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharex=True)
    for label, rows in curves.items():
        steps = [r["timesteps"] / 1e6 for r in rows]
        for ax, key in zip(axes, ("success_rate", "collision_rate"), strict=True):
            ax.plot(steps, [r[key] for r in rows], marker=".", label=label)
    axes[0].axhline(0.9, color="grey", linestyle=":", linewidth=1)
    for ax, title in zip(axes, ("success rate", "collision rate"), strict=True):
        ax.set_xlabel("env steps (millions)")
        ax.set_title(f"greedy {title}, fixed test cases")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--curve", nargs=2, action="append", required=True, metavar=("LABEL", "FILE"))
    p.add_argument("--out", required=True, help="PNG path")
    args = p.parse_args(argv)
    plot({label: read_curve(path) for label, path in args.curve}, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
