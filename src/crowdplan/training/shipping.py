"""Copy the models of a reproduce run into the package, with their provenance."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint, save_checkpoint

MODEL_KEYS = (
    "kind", "input_dim", "hidden_sizes", "encoder", "architecture", "config_toml", "episode", "best_validation", "seed",
    "il_summary",
)


def _git_commit(path: Path) -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=path, capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def ship(
    repro_dir: str | Path, dest: str | Path = WEIGHTS_DIR, names: tuple[str, ...] = ("dvl", "a2cmp")
) -> list[Path]:
    """Write ``dest/<name>.safetensors`` (weights only) and ``dest/<name>.json`` (how they were made)."""
    repro = Path(repro_dir)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    summary_file = repro / "eval" / "summary.json"
    summaries = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    pipeline = json.loads((repro / "pipeline.json").read_text()) if (repro / "pipeline.json").is_file() else {}
    written = []
    for name in names:
        tensors, meta = load_checkpoint(repro / name / "checkpoints" / "best.safetensors", kind=name)
        run_info = json.loads((repro / name / "run.json").read_text())
        model = {k: v for k, v in tensors.items() if k.startswith("model.")}
        provenance = {
            "command": run_info.get("command"),
            "seed": meta.get("seed"),
            "trained_episodes_at_best": meta.get("episode"),
            "validation_at_best": meta.get("best_validation"),
            "imitation": meta.get("il_summary"),
            "test_summary": summaries.get(name),
            "pipeline_seconds": pipeline.get("seconds"),
            "git_commit": _git_commit(repro.resolve().parent),
        }
        save_checkpoint(
            dest / f"{name}.safetensors", model, {**{k: meta.get(k) for k in MODEL_KEYS}, "provenance": provenance}
        )
        (dest / f"{name}.json").write_text(
            json.dumps({**provenance, "config_toml": meta["config_toml"]}, indent=2) + "\n"
        )
        written.append(dest / f"{name}.safetensors")
    return written
