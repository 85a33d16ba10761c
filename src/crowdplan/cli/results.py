"""``crowdplan results``: rebuild docs/results.md and the README's tables from summary JSON files."""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.errors import CrowdplanError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("results", help="write docs/results.md (and the README's tables) from summary JSON files")
    p.add_argument("--data", default="docs/data", help="folder with tables.json and the summary files")
    p.add_argument("--out", default="docs/results.md", help="Markdown file to write")
    p.add_argument("--readme", default="README.md", help="file whose <!-- results:ID --> blocks are refreshed")
    p.add_argument("--check", action="store_true", help="write nothing; fail if a file is out of date")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from crowdplan.evaluation.results import fill_markers, load_spec, missing_files, results_markdown

    data = Path(args.data)
    spec = load_spec(data)
    missing = missing_files(spec, data)
    if missing:
        print(
            f"crowdplan: {len(missing)} summary file(s) missing, shown as not measured: {', '.join(missing)}",
            file=sys.stderr,
        )
    targets = {Path(args.out): results_markdown(spec, data)}
    readme = Path(args.readme)
    if readme.is_file():
        targets[readme] = fill_markers(readme.read_text(), spec, data)
    stale = [str(p) for p, text in targets.items() if not p.is_file() or p.read_text() != text]
    if args.check:
        if stale:
            raise CrowdplanError(f"{', '.join(stale)} out of date with {str(data)!r}; run `crowdplan results`")
        return 0
    for path, text in targets.items():
        if str(path) in stale:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
    return 0
