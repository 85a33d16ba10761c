"""Figure 4 in the paper's form (three panels: DVL, A2CMP without IL, A2CMP), per training distribution.

Usage::

    python benchmarks/figure4.py --group circle /work/paper-run/runs/paper_s0 ... \\
        --group disc runs/noil_disc_paper_s0 ... --out docs/figure4.png --table docs/figure4.md

Each ``--group NAME RUN...`` names a training distribution and its run folders (training
runs, or reproduce folders whose dvl/, a2cmp/, a2cmp_noil/ sub-runs are used). Prints the
markdown table of convergence episodes beside the paper's; ``--table`` also writes it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.errors import CrowdplanError
from crowdplan.visualization.curves import find_runs
from crowdplan.visualization.figure4 import figure4, markdown_table


def main(argv=None) -> str:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--group", nargs="+", action="append", required=True, metavar=("NAME", "RUN"))
    p.add_argument("--out", required=True, help="PNG path")
    p.add_argument("--table", default=None, help="also write the markdown table here")
    p.add_argument("--window", type=int, default=100)
    args = p.parse_args(argv)
    try:
        groups = {g[0]: find_runs(g[1:]) for g in args.group if len(g) > 1}
        _, curves = figure4(groups, args.out, window=args.window)
    except CrowdplanError as e:  # a one-line message, not a traceback
        raise SystemExit(f"figure4: {e}") from None
    table = markdown_table(curves)
    if args.table:
        Path(args.table).write_text(table)
    print(table, end="")
    return table


if __name__ == "__main__":
    main()
