"""One self-contained HTML report (and its Markdown twin) of a training or reproduce run.

The HTML embeds every image and animation as a base64 ``data:`` URI and uses
no scripts, fonts, style sheets or links outside itself, so it can be mailed,
archived or opened offline and still show everything. The Markdown twin links
the same images, written into a ``<name>_files/`` folder beside it.

Inputs: a reproduce folder (``eval/summary.json``, ``eval/records_<policy>.npz``,
sub-runs with ``metrics.jsonl``), one training-run folder, or a ``crowdplan demo``
output folder (``summary.json`` and ``records_<policy>.npz`` at its top). Figures
come from saved records only: nothing is simulated here, so a report shows what was
measured. Anything that is missing is listed at the top of the page rather than
silently left out.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
from dataclasses import dataclass, field
from pathlib import Path

from crowdplan.config import Config, load_config
from crowdplan.config.legacy import load_stored_config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.metrics import summarize
from crowdplan.rollout import EpisodeRecord
from crowdplan.types import Outcome


@dataclass
class ReportInputs:
    """Everything found (or computed) for a report, with notes on what is missing."""

    root: Path
    cfg: Config
    config_text: str | None
    runs: list[Path]
    summaries: dict[str, dict]
    records: dict[str, list[EpisodeRecord]]
    notes: list[str] = field(default_factory=list)
    record_cfgs: dict[str, Config] = field(default_factory=dict)  # the config saved with each records file


def gather(root: str | Path) -> ReportInputs:
    """Collect config, summaries, records and training runs under ``root`` (see the module docstring)."""
    from crowdplan.records import load_records
    from crowdplan.visualization.curves import find_runs

    root = Path(root)
    if not root.is_dir():
        raise CrowdplanError(f"run folder {str(root)!r} does not exist")
    notes: list[str] = []
    try:
        runs = find_runs([root])
    except CrowdplanError:
        runs = []
        notes.append("No training metrics (metrics.jsonl) found: the training-curve section is empty.")
    config_path = next((p for p in [root / "config.toml", *(r / "config.toml" for r in runs)] if p.is_file()), None)
    if config_path is None:
        cfg, config_text = load_config(), None
        notes.append("No config.toml found: crowdplan's defaults are assumed.")
    else:
        cfg, config_text = load_stored_config(config_path), config_path.read_text()
    records: dict[str, list[EpisodeRecord]] = {}
    record_cfgs: dict[str, Config] = {}
    for path in sorted([*root.glob("eval/records_*.npz"), *root.glob("records_*.npz")]):
        try:
            name = path.stem.removeprefix("records_")
            records[name], record_cfgs[name] = load_records(path)
        except CrowdplanError as err:
            notes.append(f"Skipped {path.name}: {err}")
    summaries: dict[str, dict] = {}
    summary_path = next((p for p in (root / "eval" / "summary.json", root / "summary.json") if p.is_file()), None)
    if not (runs or records or summary_path):
        raise CrowdplanError(
            f"{str(root)!r} is not a run folder: it has no metrics.jsonl, eval/summary.json or "
            "records_<policy>.npz (pass a training, reproduce or demo output folder)"
        )
    if summary_path is not None:
        try:
            summaries = json.loads(summary_path.read_text())
        except json.JSONDecodeError:
            notes.append(f"{summary_path} is not valid JSON; Table 3 is computed from the records instead.")
    for name, recs in records.items():
        if name not in summaries:
            summaries[name] = summarize(recs, cfg.reward, cfg.sim.discomfort_dist_m)
            notes.append(f"Table 3 row {name!r} is computed from its saved records (no decision time measured).")
    if not records:
        notes.append(
            f"{root} holds no saved episode records (eval/records_<policy>.npz), so there are no "
            "trajectories or animations; save them with crowdplan evaluate --records FILE."
        )
    return ReportInputs(root, cfg, config_text, runs, summaries, records, notes, record_cfgs)


def _md_table_to_html(md: str) -> str:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in md.splitlines() if line.strip()]
    head, body = rows[0], [r for r in rows[2:]]
    out = ["<table><thead><tr>", *(f"<th>{html.escape(c)}</th>" for c in head), "</tr></thead><tbody>"]
    for r in body:
        out += ["<tr>", *(f"<td>{html.escape(c)}</td>" for c in r), "</tr>"]
    return "".join(out + ["</tbody></table>"])


def _pick_cases(recs: list[EpisodeRecord], n: int) -> list[EpisodeRecord]:
    return sorted(recs, key=lambda r: r.case.index)[:n]


def _pick_animated(recs: list[EpisodeRecord], n: int) -> list[EpisodeRecord]:
    """The first case, then the first failure (more instructive than another success), then the next cases."""
    ordered = sorted(recs, key=lambda r: r.case.index)
    fails = [r for r in ordered if r.outcome is not Outcome.SUCCESS]
    picks: list[EpisodeRecord] = []
    for r in [*ordered[:1], *fails[:1], *ordered]:  # case 0 may itself be the first failure: never twice
        if all(r.case != p.case for p in picks):
            picks.append(r)
    return picks[:n]


def _case_counts(summaries: dict[str, dict]) -> str:
    """How many test cases each row of Table 3 ran (the rows' numbers only compare at equal counts)."""
    counts = {name: s.get("episodes") for name, s in summaries.items()}
    known = {c for c in counts.values() if isinstance(c, int)}
    if len(known) == 1 and None not in counts.values():
        return f"Each policy ran the same {known.pop()} test cases."
    return "Test cases per policy: " + ", ".join(f"{n} {c if c is not None else 'unknown'}" for n, c in counts.items())


_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:14px}th,td{border:1px solid #bbb;padding:4px 8px;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd}
.note{background:#fff6d6;border-left:4px solid #e0a800;padding:.5em 1em;margin:.4em 0}
pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:12px}pre.config{column-count:3;column-gap:2em}figure{display:inline-block;margin:.5em}
figcaption{font-size:13px;color:#555}"""


def write_report(
    root: str | Path,
    out: str | Path,
    *,
    cases: int = 4,
    animations: int = 2,
    window: int = 100,
    dpi: int = 90,
    max_frames: int | None = 80,
    progress: bool = True,
) -> tuple[Path, Path]:
    """Write ``out`` (HTML) and its Markdown twin ``out`` with suffix ``.md``; return both paths.

    Args:
        root: reproduce folder or training-run folder.
        out: the HTML file to write; images for the Markdown go to ``<stem>_files/`` beside it.
        cases: trajectories per policy in the grid.
        animations: GIFs per policy (first case, then the first failure).
        window: moving-average window of the training curves.
        dpi, max_frames: figure resolution (animations use 80% of it) and animation length; they set the file size.
    """
    from crowdplan.evaluation.table import table3
    from crowdplan.paths import check_output_dir, check_output_file
    from crowdplan.visualization.common import figure_png
    from crowdplan.visualization.curves import training_curves_figure
    from crowdplan.visualization.scenario import scenario_figure
    from crowdplan.visualization.trajectories import trajectory_grid
    from crowdplan.visualization.video import save_animation

    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise CrowdplanError(f"report file {str(out)!r} must end in .html (the Markdown twin is written beside it)")
    check_output_file(out, "report file")
    check_output_file(out.with_suffix(".md"), "report's Markdown twin")
    check_output_dir(out.with_name(f"{out.stem}_files"), "report's image folder")
    data = gather(root)
    assets = out.with_name(f"{out.stem}_files")
    assets.mkdir(parents=True, exist_ok=True)
    html_parts: list[str] = []
    md_parts: list[str] = []

    def image(name: str, payload: bytes, caption: str) -> None:
        (assets / name).write_bytes(payload)
        mime = "image/gif" if name.endswith(".gif") else "image/png"
        uri = f"data:{mime};base64,{base64.b64encode(payload).decode('ascii')}"
        html_parts.append(
            f'<figure><img src="{uri}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
        md_parts.append(f"![{caption}]({assets.name}/{name})\n\n*{caption}*\n")

    def section(title: str) -> None:
        html_parts.append(f"<h2>{html.escape(title)}</h2>")
        md_parts.append(f"\n## {title}\n")

    def text(line: str, css: str | None = None) -> None:
        html_parts.append(f'<p class="{css}">{html.escape(line)}</p>' if css else f"<p>{html.escape(line)}</p>")
        md_parts.append(f"> {line}\n" if css else f"{line}\n")

    title = f"crowdplan report: {data.root.resolve().name}"
    stamp = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    text(f"Folder {data.root} - written {stamp}.")
    for note in data.notes:
        text(note, "note")

    section("Table 3: test results beside the paper")
    if data.summaries:
        md = table3(data.summaries, markdown=True)
        text(_case_counts(data.summaries))
        html_parts.append(_md_table_to_html(md))
        md_parts.append(md + "\n")
        text(
            "Columns: success / collision / timeout rates, mean navigation time of successful episodes, "
            "decision time per step; the last column is the paper's success/collision/timeout/time."
        )
    else:
        text("No evaluation results and no policy could be run.", "note")

    section("Training curves (paper Figure 4)")
    if data.runs:
        fig, summaries = training_curves_figure(data.runs, window=window, dpi=dpi)
        image("curves.png", figure_png(fig), f"Reward, success and collision rate over training (window {window}).")
        rows = [
            "| run | episodes | final reward (MA) | final success | final collision | converged at "
            "| reaches shared level at |",
            "|---|---|---|---|---|---|---|",
        ]
        rows += [
            f"| {s.label} | {s.episodes} | {s.final_reward_ma:.3f} | {s.final_success_rate:.2f} | "
            f"{s.final_collision_rate:.2f} | {s.convergence_episode or 'not yet'} | "
            f"{s.level_episode or 'never'} |"
            for s in summaries
        ]
        html_parts.append(_md_table_to_html("\n".join(rows)))
        md_parts.append("\n".join(rows) + "\n")
        text(
            f"Converged at: first episode after which the {window}-episode moving average of the reward stays within "
            "10% of the average's range of its final value, for at least one window. Reaches shared level at: first "
            "episode at which that average reaches 90% of the way from the lowest starting average to the best "
            f"final average of the runs shown ({summaries[0].level:.3f} here), so a flat failing curve never does."
        )
    else:
        text("No training metrics in this folder.", "note")

    section("Trajectories (paper Figure 5)")
    if not data.records:
        text("No episode records: nothing to draw.", "note")
    for name, recs in data.records.items():
        html_parts.append(f"<h3>{html.escape(name)}</h3>")
        md_parts.append(f"\n### {name}\n")
        chosen = _pick_cases(recs, cases)
        fig = trajectory_grid(chosen, dpi=dpi, panel_in=4.0)
        shown = ", ".join(str(r.case.index) for r in chosen)
        image(f"trajectories_{name}.png", figure_png(fig), f"{name}: test cases {shown}.")
    if data.records:
        first = _pick_cases(next(iter(data.records.values())), 1)[0]
        fig = scenario_figure(first, scenario=data.cfg.sim.scenario, size_m=None, dpi=dpi)
        image("scenario.png", figure_png(fig), f"The scenario of test case {first.case.index} (paper Figures 1 and 3).")

    section("Animations")
    from crowdplan.envs.actions import ActionSet

    for name, recs in data.records.items():
        run_cfg = data.record_cfgs.get(name, data.cfg)
        actions = ActionSet(run_cfg.actions, run_cfg.sim)  # the run's own headings (unicycle: turns of +-45 deg)
        for rec in _pick_animated(recs, animations):
            gif = save_animation(
                rec,
                assets / f"{name}_case{rec.case.index}.gif",
                dpi=int(dpi * 0.8),
                max_frames=max_frames,
                progress=progress,
                title=f"{name}, test case {rec.case.index}",
                actions=actions,
            )
            image(
                gif.name,
                gif.read_bytes(),
                f"{name}, case {rec.case.index}: {rec.outcome.name.lower()} at {rec.time_s:.2f} s.",
            )

    section("Configuration")
    cfg_text = data.config_text or "(no config.toml: defaults assumed)"
    html_parts.append(f'<pre class="config">{html.escape(cfg_text)}</pre>')
    md_parts.append(f"```toml\n{cfg_text}\n```\n")

    page = (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
        f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>\n"
        + "\n".join(html_parts)
        + "\n</body></html>\n"
    )
    out.write_text(page)
    md_path = out.with_suffix(".md")
    md_path.write_text(f"# {title}\n\n" + "\n".join(md_parts))
    return out, md_path
