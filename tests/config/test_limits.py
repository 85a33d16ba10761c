"""Bounds on configuration numbers: finite, physical, affordable; one-line errors from files, --set and Python."""

import dataclasses
import math
import typing

import pytest

from crowdplan.config import Config, ConfigError, DVLConfig, SimConfig, load_config
from crowdplan.config.limits import BUDGET_SECTIONS, BUDGETS, MAX_STEPS_PER_EPISODE, RANGES, ConfigValueError
from crowdplan.errors import CrowdplanError
from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint

SECTION_TYPES = {k: t for k, t in typing.get_type_hints(Config).items() if dataclasses.is_dataclass(t)}


def _keys(kind: type) -> list[str]:
    return [
        f"{name}.{key}"
        for name, cls in SECTION_TYPES.items()
        for key, hint in typing.get_type_hints(cls).items()
        if hint is kind
    ]


def one_line(overrides=(), path=None) -> str:
    with pytest.raises(ConfigError) as err:
        load_config(path, overrides)
    assert "\n" not in str(err.value) and isinstance(err.value, CrowdplanError)
    return str(err.value)


@pytest.mark.parametrize("key", _keys(float))
@pytest.mark.parametrize("value", ["Infinity", "-Infinity", "NaN", "1e400", "inf"])
def test_every_float_key_refuses_non_finite_values(key, value):
    message = one_line([f"{key}={value}"])
    assert message.startswith(f"{key}: ") and "finite" in message


@pytest.mark.parametrize("key", [*_keys(int), "seed"])
def test_every_integer_key_refuses_huge_and_infinite_values(key):
    assert one_line([f"{key}=1000000000000"]).startswith(f"{key}: ")
    assert one_line([f"{key}=Infinity"]).startswith(f"{key}: ")


def test_toml_inf_and_nan_are_refused(tmp_path):
    for text, key in (("[sim]\ntime_limit_s = inf\n", "sim.time_limit_s"), ("[reward]\nsuccess = nan\n", "reward")):
        path = tmp_path / "bad.toml"
        path.write_text(text)
        assert one_line(path=path).startswith(key)


def test_a_tiny_time_step_is_refused_instead_of_hanging():
    assert "sim.time_step_s: 1e-06 is outside the supported range" in one_line(["sim.time_step_s=1e-6"])


def test_steps_per_episode_are_capped():
    message = one_line(["sim.time_step_s=0.01", "sim.time_limit_s=1000"])
    assert message.startswith("sim.time_limit_s: 100000 steps an episode") and str(MAX_STEPS_PER_EPISODE) in message
    assert load_config(None, ["sim.time_step_s=0.01", "sim.time_limit_s=100"]).sim.max_steps == MAX_STEPS_PER_EPISODE


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("sim.human_v_pref=1000", "sim.human_v_pref: 1000 is outside"),
        ("sim.robot_radius_m=4", "sim.robot_radius_m: must be smaller than sim.circle_radius_m"),
        ("sim.circle_radius_m=1e9", "sim.circle_radius_m: 1e+09 is outside"),
        ("dvl.hidden_sizes=[100000]", "dvl.hidden_sizes: 100000 units in one layer"),
        ("dvl.momentum=2", "dvl.momentum: 2 is outside"),
        ("actions.n_headings=100000", "actions.n_headings: 100000 is outside"),
    ],
)
def test_physically_meaningless_or_unaffordable_values(override, fragment):
    assert fragment in one_line([override])


def test_integers_keep_their_precision_and_integral_floats_still_work():
    assert load_config(None, ["seed=4294967295"]).seed == 2**32 - 1
    assert load_config(None, ["sim.n_humans=10.0", "eval.episodes=1e3"]).eval.episodes == 1000


def test_sections_built_in_python_are_checked_too():
    with pytest.raises(ConfigValueError, match="sim.human_v_pref: inf is not a valid value"):
        SimConfig(human_v_pref=math.inf)
    with pytest.raises(ConfigValueError, match="dvl.il_lr: inf"):
        Config(dvl=DVLConfig(il_lr=math.inf))


def test_imitation_without_demonstrations_is_a_config_error_that_names_the_fix():
    """DVL has no run without imitation (Algorithm 1 line 1); A2CMP's is a2cmp.imitation=false, not 0 episodes."""
    dvl = one_line(["dvl.il_episodes=0"])
    assert dvl.startswith("dvl.il_episodes: ") and "give at least 1" in dvl and "a2cmp.imitation=false" in dvl
    a2 = one_line(["a2cmp.il_episodes=0"])
    assert a2.startswith("a2cmp.il_episodes: ") and "set a2cmp.imitation=false" in a2
    assert load_config(None, ["a2cmp.il_episodes=0", "a2cmp.imitation=false"]).a2cmp.il_episodes == 0
    with pytest.raises(ConfigValueError, match="dvl.il_episodes: DVL first learns V"):
        Config(dvl=DVLConfig(il_episodes=0))  # built in Python: the same check, before any trainer runs


@pytest.mark.parametrize(
    ("payload", "fragment"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "is not UTF-8 text"),
        ("[sim]\nn_humans = 3\n".encode("utf-16"), "is not UTF-8 text"),
        (b"[sim]\nn_humans = " + b"9" * 5000 + b"\n", "is not valid TOML"),
        (b"a = " + b"[" * 5000 + b"\n", "is not valid TOML"),
    ],
)
def test_unreadable_config_files_give_one_line(tmp_path, payload, fragment):
    path = tmp_path / "cfg.toml"
    path.write_bytes(payload)
    assert fragment in one_line(path=path)


def test_a_folder_as_config_file(tmp_path):
    assert "is a folder, not a file" in one_line(path=tmp_path)


def test_every_range_names_a_real_key():
    known = {"seed"} | {f"{s}.{f.name}" for s, cls in SECTION_TYPES.items() for f in dataclasses.fields(cls)}
    assert set(RANGES) <= known, sorted(set(RANGES) - known)
    budgets = {f"{s}.{name}" for s in BUDGET_SECTIONS for name in BUDGETS}
    assert {k.partition(".")[2] for k in budgets & known} == set(BUDGETS)


def test_presets_and_shipped_weights_configs_lie_within_the_bounds():
    from importlib.resources import files

    from crowdplan.config.legacy import config_from_stored_toml

    for name in ("quick", "table2", "paper"):
        load_config(files("crowdplan") / "configs" / f"{name}.toml")
    for path in sorted(WEIGHTS_DIR.glob("*.safetensors")):
        config_from_stored_toml(load_checkpoint(path)[1]["config_toml"])
