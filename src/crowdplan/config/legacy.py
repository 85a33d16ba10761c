"""Reading configurations stored by older crowdplan versions (checkpoints, run folders, records).

Options measured as no gain were removed (docs/paper-choices.md, "Tried, not adopted"), and
the three DVL mirror flags became one ``dvl.mirror``. A stored config still names the old
keys, so it is migrated before it is validated: the mirror flags are mapped to ``dvl.mirror``,
and a removed key is dropped when its value is the only behaviour left. A stored config that
used a removed option is refused with one line, because today's code would not run what it
describes. Configs a user writes get no migration: the loader rejects an old key and names
its replacement (:func:`removed_key_hint`).
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from crowdplan.config.loader import ConfigError, config_from_dict
from crowdplan.config.schema import Config

_TRIED = "measured as no gain, see docs/paper-choices.md, 'Tried, not adopted'"
_MIRROR = 'replaced by dvl.mirror = "off" | "decide" | "train"'

# Removed key -> (does the stored value match the one behaviour left?, hint for a user-written config).
REMOVED: dict[str, tuple[Callable[[Any], bool], str]] = {
    "dvl.exploratory_target": (lambda v: v == "observed", f"removed ({_TRIED}); every step is stored"),
    "dvl.store_exploratory": (lambda v: v is True, f"removed ({_TRIED}); every step is stored"),
    "dvl.weight_average_episodes": (lambda v: v == 0, f"removed ({_TRIED}); dvl.ensemble averages instead"),
    "dvl.rl_optimizer": (lambda v: v == "sgd", f"removed ({_TRIED}); DVL trains with SGD, see dvl.momentum"),
    "dvl.parallel_episodes": (lambda v: v == 1, "removed; DVL collects one episode between updates"),
    # Any thread count gave bit-identical results, so every stored value is today's behaviour.
    "dvl.member_threads": (lambda v: True, f"removed ({_TRIED}); the members run one after another"),
    "a2cmp.il_optimizer": (lambda v: v == "sgd", f"removed ({_TRIED}); imitation uses SGD with momentum 0.9"),
    "a2cmp.dagger_rounds": (lambda v: v == 0, f"removed ({_TRIED})"),
    "a2cmp.dagger_episodes": (lambda v: True, f"removed ({_TRIED})"),  # unused when dagger_rounds = 0
    "a2cmp.dagger_epochs": (lambda v: True, f"removed ({_TRIED})"),
    "dvl.mirror_decide": (lambda v: True, _MIRROR),  # mapped by _migrate_mirror
    "dvl.mirror_average": (lambda v: True, _MIRROR),
    "dvl.mirror_augment": (lambda v: True, _MIRROR),
}


def removed_key_hint(key: str) -> str | None:
    """What replaced a removed config key (full dotted name), or None if it was never removed."""
    entry = REMOVED.get(key)
    return entry[1] if entry else None


def _migrate_mirror(dvl: dict[str, Any], source: str) -> None:
    """mirror_decide / mirror_average / mirror_augment (old defaults: all true) -> dvl.mirror."""
    flags = ("mirror_decide", "mirror_average", "mirror_augment")
    if not any(f in dvl for f in flags):
        return
    decide, average, augment = (bool(dvl.pop(f, True)) for f in flags)
    if average and augment:
        mirror = "train"
    elif not average and not augment:
        mirror = "decide" if decide else "off"
    else:
        raise ConfigError(
            f"{source}: dvl.mirror_average={str(average).lower()} with dvl.mirror_augment={str(augment).lower()} "
            "is a mix crowdplan no longer trains; retrain with dvl.mirror = off, decide or train"
        )
    dvl.setdefault("mirror", mirror)


def migrate(data: dict[str, Any], source: str = "stored config") -> dict[str, Any]:
    """A stored config's nested dictionaries in today's keys (a copy); one-line error if it cannot be."""
    data = copy.deepcopy(data)
    if isinstance(data.get("dvl"), dict):
        _migrate_mirror(data["dvl"], source)
    for key, (kept, _hint) in REMOVED.items():
        section, name = key.split(".")
        table = data.get(section)
        if not isinstance(table, dict) or name not in table:
            continue
        value = table.pop(name)
        if not kept(value):
            raise ConfigError(
                f"{source} uses {key} = {value!r}, an option crowdplan no longer has ({_TRIED}); "
                "retrain with the current options"
            )
    return data


def config_from_stored_toml(text: str, source: str = "stored config") -> Config:
    """Validate a stored config's TOML text (a checkpoint's ``config_toml``, a record's), migrated."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{source} is not valid TOML: {err}") from None
    return config_from_dict(migrate(data, source))


def load_stored_config(path: str | Path) -> Config:
    """A run folder's ``config.toml``, migrated from older key names."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    return config_from_stored_toml(p.read_text(), f"config file {str(p)!r}")
