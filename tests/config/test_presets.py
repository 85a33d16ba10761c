"""Named presets: --config paper | table2 | quick resolve to the packaged files."""

import dataclasses

import pytest

from crowdplan.cli.main import main
from crowdplan.config import Config, ConfigError, load_config
from crowdplan.config.presets import PresetError, preset_names
from crowdplan.errors import CrowdplanError


def departures(cfg: Config) -> dict[str, object]:
    """Dotted keys whose value differs from crowdplan's defaults."""
    out, default = {}, Config()
    for f in dataclasses.fields(cfg):
        a, b = getattr(cfg, f.name), getattr(default, f.name)
        if dataclasses.is_dataclass(a):
            out.update(
                {
                    f"{f.name}.{g.name}": getattr(a, g.name)
                    for g in dataclasses.fields(a)
                    if getattr(a, g.name) != getattr(b, g.name)
                }
            )
        elif a != b:
            out[f.name] = a
    return out


def test_the_paper_preset_is_the_paper_as_written():
    assert departures(load_config("paper")) == {
        "dvl.ensemble": 1,
        "dvl.mirror": "off",
        "a2cmp.lr": 0.001,
        "a2cmp.entropy_coef": 0.01,
        "a2cmp.td_lambda": 0.0,
        "a2cmp.policy_loss": "log",
        "a2cmp.update_per": "experience",
        "a2cmp.normalize_advantage": False,
        "a2cmp.il_regret_coef": 0.0,
        "a2cmp.act_batch": 1,
        "sim.train_positions": "disc",
    }


def test_table2_and_quick_presets_and_overrides_on_top():
    assert departures(load_config("table2")) == {"a2cmp.lr": 0.001, "a2cmp.entropy_coef": 0.01}
    quick = load_config("quick", ["dvl.rl_episodes=3"])
    assert quick.dvl.rl_episodes == 3 and quick.dvl.il_episodes == 40
    assert preset_names() == ["paper", "quick", "robust", "robust_sarl", "table2"]


def test_an_unknown_preset_is_a_one_line_error_listing_the_presets(capsys):
    with pytest.raises(PresetError) as err:
        load_config("papr")
    assert str(err.value) == "no config file or preset named 'papr'; presets: paper, quick, robust, robust_sarl, table2"
    assert isinstance(err.value, CrowdplanError)
    assert main(["evaluate", "--config", "papr", "--episodes", "1"]) == 2
    assert capsys.readouterr().err == f"crowdplan: error: {err.value}\n"
    with pytest.raises(ConfigError, match="does not exist"):
        load_config("configs/paper.toml")  # a path is a path, never a preset


def test_an_existing_file_wins_over_a_preset_of_the_same_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper").write_text("[sim]\nn_humans = 3\n")
    assert load_config("paper").sim.n_humans == 3 and load_config("paper").dvl.ensemble == 3


def test_the_robust_preset_fine_tunes_the_shipped_attention_model_across_the_suite():
    cfg = load_config("robust")
    ac = cfg.a2cmp
    assert (ac.encoder, ac.init_from, ac.map_aware, ac.mixture, ac.store_timeouts, ac.act_batch) == (
        "attention",
        "a2cmp_attention",
        True,
        "suite",
        True,
        1,
    )
    assert cfg.reward.shaping == "progress"


def test_the_robust_sarl_preset_fine_tunes_the_shipped_sarl_across_the_suite_without_shaping():
    cfg = load_config("robust_sarl")
    dc = cfg.dvl
    assert (dc.value_net, dc.init_from, dc.map_aware, dc.mixture, dc.store_timeouts) == (
        "attention",
        "sarl",
        True,
        "suite",
        True,
    )
    assert (dc.batches_per_episode, dc.epsilon_start, dc.epsilon_end, dc.heading_feature) == (25, 0.1, 0.1, False)
    assert (dc.rl_episodes, dc.validation_every) == (2000, 250)  # docs/sarl-schedule.md: 2000 beat 1000
    assert cfg.reward.shaping == "none"  # the start's value means what the new targets mean
