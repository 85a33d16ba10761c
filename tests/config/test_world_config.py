"""The [world] section: every key is validated with a one-line error, and it round-trips through TOML."""

import dataclasses

import pytest

from crowdplan.config import ConfigError, WorldConfig, config_from_dict, load_config, save_config


@pytest.mark.parametrize(
    ("world", "fragment"),
    [
        ({"scene": "forest"}, "world.scene: 'forest' is not one of open, corridor"),
        ({"obstacles": [[0, 0, 1]]}, "world.obstacles[0]: needs an even number"),
        ({"obstacles": [[0, 0]]}, "world.obstacles[0]: needs an even number (>= 4)"),
        ({"obstacles": [[0, 0, 1, "x"]]}, "world.obstacles[0]: expected a number, got 'x'"),
        ({"obstacles": [[[0, 0], [1, 0], [1, 1]]]}, "world.obstacles[0][0]: expected a number, got the list [0, 0]"),
        ({"obstacle_size_m": [[0.4], 1.0]}, "world.obstacle_size_m[0]: expected a number, got the list [0.4]"),
        ({"n_random_obstacles": 51}, "world.n_random_obstacles: must be between 0 and 50"),
        ({"obstacle_size_m": [1.0]}, "world.obstacle_size_m: give two numbers"),
        ({"obstacle_size_m": [1.0, 0.5]}, "world.obstacle_size_m: needs 0 < low <= high"),
        ({"corridor_width_m": 0}, "world.corridor_width_m: must lie in (0, 50]"),
        ({"door_width_m": 5.0}, "world.door_width_m: must lie in (0, corridor_width_m]"),
        ({"observed_obstacles": -1}, "world.observed_obstacles: must be between 0 and 64"),
        ({"human_models": ["zombie"], "model_shares": [1]}, "world.human_models: 'zombie' is not one of"),
        ({"human_models": ["orca", "orca"], "model_shares": [0.5, 0.5]}, "world.human_models: lists a model twice"),
        ({"human_models": ["orca", "standing"]}, "world.model_shares: give one share per entry of world.human_models"),
        ({"human_models": ["orca"], "model_shares": [0.5, 0.5]}, "world.model_shares: give one share per entry"),
        ({"human_models": ["orca", "standing"], "model_shares": [0.5, 0.6]}, "world.model_shares: shares must sum"),
        ({"human_models": ["orca", "standing"], "model_shares": [1.5, -0.5]}, "non-negative"),
        ({"human_v_pref_range": [0.0, 1.0]}, "world.human_v_pref_range: needs 0 < low <= high"),
        ({"human_radius_range": [0.3]}, "world.human_radius_range: give two numbers"),
        ({"group_size": 0}, "world.group_size: must be between 1 and 5"),
        ({"tracks_file": 3}, "world.tracks_file: expected a string"),
        ({"tracks_frame_s": 0}, "world.tracks_frame_s: must lie in (0, 60] seconds"),
        ({"tracks_centre": 1}, "world.tracks_centre: expected true or false"),
        ({"tracks_mode": "crowd"}, "world.tracks_mode: 'crowd' is not one of walkers, scene"),
        (
            {"tracks_mode": "scene"},
            'world.tracks_mode: a replayed scene is the whole crowd; set world.human_models = ["replay"]',
        ),
        ({"human_v_pref_range": [1.0, 20.0]}, "world.human_v_pref_range: high must be at most 10"),
        ({"obstacles": [[0, 0, 1e6, 0]]}, "world.obstacles[0]: coordinates lie within +-1000 m"),
        ({"obstacles": [[0, 0, 1, 0]] * 201}, "world.obstacles: at most 200 obstacles"),
        ({"doors": 2}, "unknown config key 'world.doors'"),
    ],
)
def test_bad_world_settings_are_one_line_errors(world, fragment):
    with pytest.raises(ConfigError) as err:
        config_from_dict({"world": world})
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_every_key_round_trips_through_toml(tmp_path):
    world = WorldConfig(
        scene="random_obstacles",
        obstacles=((0.0, 0.0, 1.0, 0.0), (2.0, 2.0, 3.0, 2.0, 3.0, 3.0)),
        n_random_obstacles=2,
        obstacle_size_m=(0.5, 0.8),
        corridor_width_m=5.0,
        door_width_m=1.0,
        observed_obstacles=6,
        human_models=("replay",),
        model_shares=(1.0,),
        human_v_pref_range=(0.5, 1.2),
        human_radius_range=(0.25, 0.4),
        group_size=2,
        tracks_file="t.txt",
        tracks_frame_s=0.5,
        tracks_centre=True,
        tracks_mode="scene",
    )
    changed = {
        f.name for f in dataclasses.fields(WorldConfig) if getattr(world, f.name) != getattr(WorldConfig(), f.name)
    }
    assert changed == {f.name for f in dataclasses.fields(WorldConfig)}  # the test sets every key
    cfg = dataclasses.replace(config_from_dict({}), world=world)
    save_config(cfg, tmp_path / "c.toml")
    assert load_config(tmp_path / "c.toml") == cfg
    assert not world.is_default and WorldConfig().is_default
    assert world.has_obstacles and not WorldConfig().has_obstacles


def test_overrides_set_world_keys():
    cfg = load_config(None, ["world.scene=corridor", 'world.human_models=["standing"]', "world.model_shares=[1]"])
    assert cfg.world.scene == "corridor" and cfg.world.human_models == ("standing",)


def test_many_obstacles_are_allowed():
    cfg = config_from_dict({"world": {"obstacles": [[k, 0, k + 0.5, 0] for k in range(40)]}})
    assert len(cfg.world.obstacles) == 40


def test_a_single_human_model_needs_no_shares() -> None:
    world = config_from_dict({"world": {"human_models": ["replay"]}}).world
    assert world.model_shares == (1.0,)
    assert load_config(None, ['world.human_models=["social_force"]']).world.model_shares == (1.0,)
