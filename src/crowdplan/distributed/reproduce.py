"""``crowdplan reproduce --seeds``: the paper pipeline of several seeds as one sweep.

The seeds run as the tasks of ``crowdplan sweep`` (DVL, A2CMP, the ablation, evaluation,
each seed's report), on Ray or one after another with ``--serial``, so several seeds
use several cores and give the same weights and metrics either way. The sweep file is
generated from the command's settings and kept as ``OUT/sweep.toml``: a rerun of the
same command, or ``--resume``, continues the folder from it.
"""

from __future__ import annotations

import json
import shutil
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path

from crowdplan.distributed.spec import SweepSpec, parse_sweep
from crowdplan.distributed.sweep import SweepError, run_sweep
from crowdplan.pipeline import EVAL_POLICIES


def sweep_text(
    config: str | None, overrides: Sequence[str], seeds: Sequence[int], episodes: int, report: tuple[int, int]
) -> str:
    """The sweep file of one ``reproduce --seeds`` command: every policy, the ablation, a report per seed."""
    if config is not None and Path(config).is_file():
        config = str(Path(config).resolve())  # the sweep file lives in OUT; a relative path would move
    lines = ["# Written by crowdplan reproduce --seeds; --resume continues the folder with this file."]
    if config is not None:
        lines.append(f"config = {json.dumps(config)}")
    lines += [
        f"seeds = {json.dumps(list(seeds))}",
        f"set = {json.dumps(list(overrides))}",
        "ablation = true",
        "variant_folder = false",
        "",
        "[evaluate]",
        f"policies = {json.dumps(list(EVAL_POLICIES))}",
        f"episodes = {episodes}",
        "",
        "[report]",
        f"animations = {report[0]}",
        f"max_frames = {report[1]}",
    ]
    return "\n".join(lines) + "\n"


def _spec(text: str, sweep_file: Path) -> SweepSpec:
    return parse_sweep(tomllib.loads(text), sweep_file, text)


def plan(
    out: Path, text: str | None, seeds: Sequence[int] | None, resume: bool, overwrite: bool
) -> tuple[SweepSpec, bool]:
    """(the sweep, whether it continues ``out``): checked before any folder is made or deleted.

    ``text`` is the sweep asked for now (None with ``--resume``, which uses the folder's own).
    """
    sweep_file = out / "sweep.toml"
    started = (out / "sweep.json").is_file() and sweep_file.is_file()
    if resume:
        if not started:
            raise SweepError(
                f"cannot resume {str(out)!r}: it holds no sweep.toml and sweep.json of a reproduce --seeds run"
            )
        spec = _spec(sweep_file.read_text(), sweep_file)
        if seeds is not None and tuple(seeds) != spec.seeds:
            raise SweepError(
                f"{str(out)!r} runs seeds {','.join(map(str, spec.seeds))}, not {','.join(map(str, seeds))}; "
                "drop --seeds with --resume, or choose another --out"
            )
        return spec, True
    assert text is not None
    spec = _spec(text, sweep_file)
    if started and sweep_file.read_text() == text:
        return spec, True  # the same command again: continue it, as the one-seed pipeline does with --resume
    if started and not overwrite:
        raise SweepError(
            f"{str(out)!r} was started with other seeds or settings (its sweep.toml); pass the same ones, "
            "--resume, --overwrite or another --out"
        )
    return spec, False


def run_seeds(
    spec: SweepSpec,
    out: Path,
    resume: bool,
    overwrite: bool,
    serial: bool,
    address: str | None = None,
    num_cpus: int | None = None,
    say: Callable[[str], None] | None = None,
) -> str:
    """Run (or continue) the sweep, then ``seeds.json`` and ``seeds.md``; returns the seeds table."""
    from crowdplan.evaluation.seeds import aggregate, seeds_table

    if overwrite and not resume and (out / "sweep.json").is_file():
        shutil.rmtree(out)  # only a folder this command made: plan() found its sweep.json and sweep.toml
    run_sweep(spec, out, resume=resume, serial=serial, address=address, num_cpus=num_cpus, say=say)
    agg = aggregate([out / f"seed{s}" / "eval" / "summary.json" for s in spec.seeds])
    (out / "seeds.json").write_text(json.dumps(agg, indent=2) + "\n")
    table = seeds_table(agg)
    shown = ",".join(map(str, spec.seeds))
    (out / "seeds.md").write_text(f"# Mean ± std (min-max) over seeds {shown}\n\n{table}\n")
    return table
