"""Copy the models of a reproduce run into the package, with their provenance."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint, save_checkpoint

MODEL_KEYS = (
    "kind",
    "input_dim",
    "hidden_sizes",
    "encoder",
    "value_net",
    "architecture",
    "config_toml",
    "episode",
    "best_validation",
    "seed",
    "il_summary",
)


def _git_commit(path: Path) -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=path, capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def ship_run(
    run_dir: str | Path,
    name: str,
    dest: str | Path = WEIGHTS_DIR,
    test_summary: dict | None = None,
    pipeline_seconds: dict | None = None,
) -> Path:
    """Write ``dest/<name>.safetensors`` (weights only) and ``dest/<name>.json`` from one training run's best model."""
    run = Path(run_dir)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    tensors, meta = load_checkpoint(run / "checkpoints" / "best.safetensors")
    run_info = json.loads((run / "run.json").read_text())
    model = {k: v for k, v in tensors.items() if k.startswith("model.")}
    provenance = {
        "command": run_info.get("command"),
        "seed": meta.get("seed"),
        "trained_episodes_at_best": meta.get("episode"),
        "validation_at_best": meta.get("best_validation"),
        "imitation": meta.get("il_summary"),
        "test_summary": test_summary,
        "pipeline_seconds": pipeline_seconds,
        "git_commit": _git_commit(run.resolve().parent),
    }
    save_checkpoint(
        dest / f"{name}.safetensors", model, {**{k: meta.get(k) for k in MODEL_KEYS}, "provenance": provenance}
    )
    (dest / f"{name}.json").write_text(json.dumps({**provenance, "config_toml": meta["config_toml"]}, indent=2) + "\n")
    return dest / f"{name}.safetensors"


def ship(
    repro_dir: str | Path, dest: str | Path = WEIGHTS_DIR, names: tuple[str, ...] = ("dvl", "a2cmp")
) -> list[Path]:
    """Ship the DVL and A2CMP of a reproduce run (see :func:`ship_run`), with its test results."""
    repro = Path(repro_dir)
    summary_file = repro / "eval" / "summary.json"
    summaries = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    pipeline = json.loads((repro / "pipeline.json").read_text()) if (repro / "pipeline.json").is_file() else {}
    return [ship_run(repro / name, name, dest, summaries.get(name), pipeline.get("seconds")) for name in names]
