"""The README's main job on the shipped weights (few cases, so it stays quick)."""

import json

from crowdplan.cli.main import main
from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint


def test_shipped_weights_carry_provenance():
    for name in ("dvl", "a2cmp"):
        _, meta = load_checkpoint(WEIGHTS_DIR / f"{name}.safetensors", kind=name)
        prov = meta["provenance"]
        assert prov["seed"] is not None and prov["command"]
        assert "config_toml" in meta
        assert json.loads((WEIGHTS_DIR / f"{name}.json").read_text())["seed"] == prov["seed"]


def test_demo_runs_on_shipped_weights(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--episodes", "3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "a2cmp" in text and "dvl" in text and "orca" in text
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"orca", "straight", "dvl", "a2cmp"} and summary["a2cmp"]["episodes"] == 3
    assert (out / "trajectories.png").stat().st_size > 10_000
    assert (out / "a2cmp.gif").stat().st_size > 10_000
