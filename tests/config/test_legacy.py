"""Stored configs from older crowdplan versions: migrated when read, refused when they used a removed option."""

import pytest

from crowdplan.config import ConfigError, load_config
from crowdplan.config.legacy import REMOVED, config_from_stored_toml, load_stored_config, migrate
from crowdplan.config.loader import to_toml

OLD_DEFAULTS = """
[dvl]
rl_optimizer = "sgd"
store_exploratory = true
exploratory_target = "observed"
parallel_episodes = 1
weight_average_episodes = 0
member_threads = 2
{mirror}
[a2cmp]
il_optimizer = "sgd"
dagger_rounds = 0
dagger_episodes = 500
dagger_epochs = 10
"""


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        ("", "train"),  # flags absent: the old defaults, all true
        ("mirror_decide = true\nmirror_average = true\nmirror_augment = true", "train"),
        ("mirror_decide = false\nmirror_average = true\nmirror_augment = true", "train"),  # average implied decide
        ("mirror_average = false\nmirror_augment = false", "decide"),  # shipped a2cmp_attention's teacher config
        ("mirror_decide = true\nmirror_average = false\nmirror_augment = false", "decide"),
        ("mirror_decide = false\nmirror_average = false\nmirror_augment = false", "off"),  # the paper-as-written runs
    ],
)
def test_old_mirror_flags_map_to_dvl_mirror_and_kept_defaults_are_dropped(flags, expected):
    cfg = config_from_stored_toml(OLD_DEFAULTS.format(mirror=flags))
    assert cfg.dvl.mirror == expected
    assert cfg.dvl.mirrored_decisions == (expected != "off")
    assert cfg.dvl.mirrored_training == (expected == "train")


@pytest.mark.parametrize(
    ("line", "key"),
    [
        ('[dvl]\nrl_optimizer = "adam"', "dvl.rl_optimizer"),
        ("[dvl]\nstore_exploratory = false", "dvl.store_exploratory"),
        ('[dvl]\nexploratory_target = "truncated"', "dvl.exploratory_target"),
        ("[dvl]\nweight_average_episodes = 200", "dvl.weight_average_episodes"),
        ("[dvl]\nparallel_episodes = 4", "dvl.parallel_episodes"),
        ('[a2cmp]\nil_optimizer = "adam"', "a2cmp.il_optimizer"),
        ("[a2cmp]\ndagger_rounds = 6", "a2cmp.dagger_rounds"),
        ("[dvl]\nmirror_average = true\nmirror_augment = false", "dvl.mirror_average"),
    ],
)
def test_a_stored_config_that_used_a_removed_option_is_a_one_line_error(line, key):
    with pytest.raises(ConfigError) as err:
        config_from_stored_toml(line, "checkpoint 'x'")
    message = str(err.value)
    assert "\n" not in message and message.startswith("checkpoint 'x'") and key in message


@pytest.mark.parametrize("key", sorted(REMOVED))
def test_a_user_written_removed_key_is_unknown_and_names_its_replacement(key):
    value = {"dvl.rl_optimizer": "sgd"}.get(key, "1")
    with pytest.raises(ConfigError) as err:
        load_config(overrides=[f"{key}={value}"])
    message = str(err.value)
    assert message.startswith(f"unknown config key {key!r}: ") and "\n" not in message
    assert ("dvl.mirror" in message) if "mirror" in key else ("removed" in message)


def test_migration_copies_and_leaves_todays_configs_unchanged():
    data = {"dvl": {"mirror_average": False, "mirror_augment": False}}
    assert migrate(data) == {"dvl": {"mirror": "decide"}} and data == {
        "dvl": {"mirror_average": False, "mirror_augment": False}
    }
    cfg = load_config(overrides=["dvl.mirror=off", "dvl.ensemble=1"])
    assert config_from_stored_toml(to_toml(cfg)) == cfg


def test_a_run_folders_old_config_toml_loads(tmp_path):
    path = tmp_path / "config.toml"
    path.write_text(OLD_DEFAULTS.format(mirror="mirror_decide = false\nmirror_average = false\nmirror_augment = false"))
    assert load_stored_config(path).dvl.mirror == "off"
    with pytest.raises(ConfigError, match="does not exist"):
        load_stored_config(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[dvl\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_stored_config(tmp_path / "bad.toml")


def test_an_old_run_folder_resumes_with_its_old_keys(tmp_path, capsys):
    from crowdplan.cli.main import main

    out = tmp_path / "run"
    tiny = ["--set", "dvl.il_episodes=4", "--set", "dvl.il_epochs=1", "--set", "dvl.rl_episodes=2"]
    assert main(["train", "dvl", "--out", str(out), "--quiet", *tiny, "--set", "dvl.validation_cases=0"]) == 0
    config = out / "config.toml"  # as an older crowdplan wrote it: the mirror flags, Adam's key
    old = config.read_text().replace('mirror = "train"', "mirror_average = false\nmirror_augment = false")
    config.write_text(old.replace("[dvl]\n", '[dvl]\nrl_optimizer = "sgd"\n'))
    assert main(["train", "dvl", "--resume", str(out), "--quiet"]) == 0
    config.write_text(old.replace("[dvl]\n", '[dvl]\nrl_optimizer = "adam"\n'))
    assert main(["train", "dvl", "--resume", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "dvl.rl_optimizer = 'adam'" in err
