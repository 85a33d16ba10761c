"""Configuration: paper defaults, one-line errors with suggestions, TOML round trip, --set overrides."""

import dataclasses

import pytest

from crowdplan.config import Config, ConfigError, SimConfig, config_from_dict, load_config, save_config
from crowdplan.config.loader import apply_overrides, to_toml
from crowdplan.errors import CrowdplanError


def one_line_error(overrides=(), data=None, path=None) -> str:
    with pytest.raises(ConfigError) as err:
        if data is not None:
            config_from_dict(data)
        else:
            load_config(path, overrides)
    message = str(err.value)
    assert "\n" not in message and message
    assert isinstance(err.value, CrowdplanError)
    return message


def test_defaults_keep_the_papers_scene_reward_and_actions():
    cfg = load_config()
    assert cfg == Config()
    assert cfg.sim.n_humans == 5 and cfg.sim.time_step_s == 0.25 and cfg.sim.time_limit_s == 25.0
    assert cfg.sim.circle_radius_m == 4.0 and cfg.sim.robot_visible and cfg.sim.max_steps == 100
    assert cfg.orca.neighbor_dist_m == 10.0 and cfg.orca.max_neighbors == 10 and cfg.orca.time_horizon_s == 5.0
    assert (cfg.reward.collision, cfg.reward.success, cfg.reward.timeout) == (-0.25, 1.0, 0.0)
    assert (cfg.actions.n_headings, cfg.actions.n_speeds) == (16, 5)


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["sim.n_human=3"], "unknown config key 'sim.n_human' (did you mean 'n_humans'?)"),
        (["simm.n_humans=3"], "unknown config key 'simm' (did you mean 'sim'?)"),
        (["orca.neighbour_dist_m=3"], "unknown config key 'orca.neighbour_dist_m' (did you mean 'neighbor_dist_m'?)"),
        (["sedd=3"], "unknown config key 'sedd' (did you mean 'seed'?)"),
    ],
)
def test_unknown_keys_at_any_depth_name_the_key_and_suggest(overrides, expected):
    assert one_line_error(overrides) == expected


def test_unknown_key_without_a_close_match_lists_the_known_ones():
    message = one_line_error(data={"eval": {"zzz": 1}})
    assert message.startswith("unknown config key 'eval.zzz' (known: ") and "episodes" in message


def test_unknown_key_in_a_toml_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[sim]\nn_humans = 3\n\n[reward]\ncolission = -1.0\n")
    assert one_line_error(path=path) == "unknown config key 'reward.colission' (did you mean 'collision'?)"


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        (["sim.n_humans=five"], "sim.n_humans: expected an integer, got 'five'"),
        (["sim.n_humans=2.5"], "sim.n_humans: expected an integer"),
        (["sim.robot_visible=maybe"], "sim.robot_visible: expected true or false"),
        (["sim.time_step_s=fast"], "sim.time_step_s: expected a number"),
        (["reward.collision=nan"], "reward.collision: NaN is not a valid value"),
        (["sim.scenario=3"], "sim.scenario: expected a string"),
        (["sim=3"], "sim: expected a table of settings"),
        (["dvl.hidden_sizes=true"], "dvl.hidden_sizes: expected a list"),
    ],
)
def test_bad_types(overrides, fragment):
    assert fragment in one_line_error(overrides)


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["sim.n_humans=-1"], "sim.n_humans: must be between 0 and 500"),
        (["sim.time_step_s=0"], "sim.time_step_s: must be positive"),
        (["sim.time_limit_s=0.1"], "sim.time_limit_s: must be at least one time step"),
        (["sim.scenario=maze"], "sim.scenario: 'maze' is not one of circle_crossing, square_crossing"),
        (["reward.discount=1.5"], "reward.discount: must lie in (0, 1]"),
        (["reward.discomfort_form=paper"], "reward.discomfort_form: 'paper' is not one of cadrl, crowdnav, none"),
        (["orca.max_neighbors=0"], "orca.max_neighbors: must be at least 1"),
        (["seed=-3"], "seed: must be non-negative"),
        (["dvl.ensemble=0"], "dvl.ensemble: must be at least 1"),
        (["dvl.slot_order=random"], "dvl.slot_order: 'random' is not one of decision, candidate"),
        (["a2cmp.mixture=all"], "a2cmp.mixture: 'all' is not one of none, suite"),
        (["a2cmp.map_aware=true"], "a2cmp.map_aware: obstacle edges join the crowd, which only the attention"),
        (
            ["a2cmp.mixture=suite", "a2cmp.encoder=attention"],
            "a2cmp.mixture: the suite's scenes have obstacles; set a2cmp.map_aware=true",
        ),
        (
            ["a2cmp.mixture=suite", "a2cmp.encoder=attention", "a2cmp.map_aware=true"],
            "a2cmp.mixture: imitation runs in one world; train the mixture from a2cmp.init_from=MODEL",
        ),
        (["a2cmp.act_batch=0"], "a2cmp.act_batch: must be at least 1"),
        (["dvl.mixture=all"], "dvl.mixture: 'all' is not one of none, suite"),
        (["dvl.map_aware=true"], "dvl.map_aware: obstacle edges join the crowd, which only SARL's attention"),
        (
            ["dvl.map_aware=true", "dvl.value_net=attention"],
            "dvl.map_aware: MapAware hides the robot's heading but the lookahead's next states carry",
        ),
        (
            ["dvl.mixture=suite", "dvl.value_net=attention"],
            "dvl.mixture: the suite's scenes have obstacles; set dvl.map_aware=true",
        ),
        (
            ["dvl.mixture=suite", "dvl.value_net=attention", "dvl.map_aware=true", "dvl.heading_feature=false"],
            "dvl.mixture: imitation runs in one world; train the mixture from a trained SARL with dvl.init_from",
        ),
    ],
)
def test_bad_ranges(overrides, expected):
    assert one_line_error(overrides).startswith(expected)


def test_sections_validate_when_built_directly():
    with pytest.raises(CrowdplanError, match="sim.n_humans: must be between 0 and 500"):
        SimConfig(n_humans=-1)


def test_toml_round_trip(tmp_path):
    cfg = load_config(
        None,
        [
            "sim.n_humans=12",
            "sim.robot_visible=false",
            "sim.scenario=square_crossing",
            "sim.time_step_s=0.1",
            "reward.discomfort_form=crowdnav",
            "dvl.hidden_sizes=[64, 32]",
            "a2cmp.imitation=false",
            "seed=7",
        ],
    )
    path = tmp_path / "config.toml"
    save_config(cfg, path)
    assert path.read_text() == to_toml(cfg)
    again = load_config(path)
    assert again == cfg
    assert again.dvl.hidden_sizes == (64, 32) and isinstance(again.dvl.hidden_sizes, tuple)
    three = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, n_humans=3))
    assert load_config(path, ["sim.n_humans=3"]) == three
    save_config(Config(), path)
    assert load_config(path) == Config()


def test_set_parsing():
    data = apply_overrides(
        {},
        [
            "sim.n_humans=10",
            "sim.robot_visible=false",
            "sim.scenario=square_crossing",
            " reward.collision = -0.5 ",
            "dvl.hidden_sizes=[8, 4]",
            "seed=3",
        ],
    )
    assert data == {
        "sim": {"n_humans": 10, "robot_visible": False, "scenario": "square_crossing"},
        "reward": {"collision": -0.5},
        "dvl": {"hidden_sizes": [8, 4]},
        "seed": 3,
    }
    cfg = load_config(None, ["dvl.hidden_sizes=8,4", "sim.robot_visible=no", "sim.n_humans=10.0"])
    assert cfg.dvl.hidden_sizes == (8, 4) and cfg.sim.robot_visible is False and cfg.sim.n_humans == 10
    assert load_config(None, ["sim.n_humans=1", "sim.n_humans=2"]).sim.n_humans == 2  # the last one wins


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("sim.n_humans", "is not of the form section.key=value"),
        ("=3", "names no key"),
    ],
)
def test_malformed_overrides(override, fragment):
    assert fragment in one_line_error([override])


def test_override_into_a_value_that_is_not_a_section():
    with pytest.raises(ConfigError, match="'n_humans' is not a section"):
        apply_overrides({"sim": {"n_humans": 3}}, ["sim.n_humans.x=1"])


def test_missing_and_invalid_files(tmp_path):
    assert "does not exist" in one_line_error(path=tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[sim\nn_humans = 3\n")
    assert "is not valid TOML" in one_line_error(path=bad)


def test_the_shipped_table2_config_restores_the_papers_a2cmp_step_size_and_entropy():
    from importlib import resources

    from crowdplan.config import load_config

    default, paper = load_config(), load_config(resources.files("crowdplan") / "configs" / "table2.toml")
    assert (paper.a2cmp.lr, paper.a2cmp.entropy_coef) == (0.001, 0.01)  # Table 2
    assert (default.a2cmp.lr, default.a2cmp.entropy_coef) != (0.001, 0.01)
    assert paper.dvl == default.dvl and paper.sim == default.sim  # nothing else differs
