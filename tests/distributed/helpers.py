"""Helpers of the sweep tests: the tiny sweep file, and checks that two sweep folders hold the same results."""

import json
from pathlib import Path

import torch

from crowdplan.training.checkpoint import load_checkpoint

# Two humans and more imitation epochs so the quick DVL reaches the goal often enough to teach A2CMP.
TINY = """
config = "quick"
seeds = [0, 1]
set = ["sim.n_humans=2", "dvl.il_epochs=10", "dvl.rl_episodes=10", "a2cmp.rl_episodes=6",
       "a2cmp.validation_every=3", "a2cmp.checkpoint_every=3", "a2cmp.validation_cases=2"]

[evaluate]
policies = ["orca", "dvl", "a2cmp"]
episodes = 4
shards = 2
"""


def write_spec(folder: Path, text: str = TINY, name: str = "tiny.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def checkpoints(root: Path) -> dict[str, dict[str, torch.Tensor]]:
    """Every checkpoint's tensors (weights, optimiser, replay memory, RNG) under a sweep folder."""
    return {str(p.relative_to(root)): load_checkpoint(p)[0] for p in sorted(root.rglob("checkpoints/*.safetensors"))}


def assert_same_checkpoints(a: Path, b: Path) -> None:
    ca, cb = checkpoints(a), checkpoints(b)
    assert ca and list(ca) == list(cb)
    for name in ca:
        assert list(ca[name]) == list(cb[name]), name
        for key, tensor in ca[name].items():
            assert torch.equal(tensor, cb[name][key]), f"{name}: {key}"


def without_timing(doc):
    """A summary or results document without the wall-clock decision times (they differ run to run)."""
    if isinstance(doc, dict):
        return {k: without_timing(v) for k, v in doc.items() if k != "decision_time_ms"}
    return doc


def assert_same_results(a: Path, b: Path) -> None:
    sa = sorted(p.relative_to(a) for p in a.rglob("eval/summary.json"))
    assert sa and sa == sorted(p.relative_to(b) for p in b.rglob("eval/summary.json"))
    for rel in sa:
        assert without_timing(json.loads((a / rel).read_text())) == without_timing(json.loads((b / rel).read_text()))
        for csv in (a / rel).parent.glob("episodes_*.csv"):
            assert csv.read_text() == (b / rel.parent / csv.name).read_text()
    ra, rb = (json.loads((x / "results.json").read_text()) for x in (a, b))
    assert without_timing(ra) == without_timing(rb)
