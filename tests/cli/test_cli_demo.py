"""The README's main job on the shipped weights (few cases, so it stays quick)."""

import json

from crowdplan.cli.main import main
from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint


def test_shipped_weights_carry_provenance():
    for name in ("dvl", "a2cmp", "a2cmp_attention", "a2cmp_attention_dense"):
        _, meta = load_checkpoint(WEIGHTS_DIR / f"{name}.safetensors", kind=name.split("_")[0])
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


def test_shipped_attention_model_acts_in_a_crowd_it_was_not_trained_on():
    import numpy as np

    from crowdplan.config import load_config
    from crowdplan.policies.registry import make_policy
    from crowdplan.rollout import cases_for, run_episodes

    cfg = load_config(overrides=["sim.n_humans=8", "sim.circle_radius_m=5"])
    rec = run_episodes(cfg, make_policy("a2cmp_attention", cfg), cases_for("test", 1), np.random.default_rng(0))[0]
    assert rec.extras["attention"].shape == (rec.steps, 8)


def test_ship_one_training_run(tmp_path, capsys):
    from crowdplan.config import load_config
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.a2cmp import A2CMPTrainer

    over = ["a2cmp.encoder=attention", "a2cmp.imitation=false", "a2cmp.rl_episodes=2", "a2cmp.validation_cases=2"]
    A2CMPTrainer(load_config(overrides=over), tmp_path / "run", progress=False).train()
    dest = tmp_path / "weights"
    args = ["ship-weights", "--run", str(tmp_path / "run"), "--name", "a2cmp_attention", "--episodes", "2"]
    assert main([*args, "--dest", str(dest)]) == 0
    meta = json.loads((dest / "a2cmp_attention.json").read_text())
    assert meta["test_summary"]["episodes"] == 2 and meta["command"]
    pol = make_policy("a2cmp_attention", load_config(), dest / "a2cmp_attention.safetensors")
    assert pol.name == "a2cmp_attention"
    assert main(["ship-weights", "--run", str(tmp_path / "run")]) == 2
    assert "--name" in capsys.readouterr().err
