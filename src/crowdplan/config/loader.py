"""Loading, overriding and saving configurations (TOML), with one-line errors.

Unknown keys are rejected at any depth with a "did you mean" hint; values are
type-checked against the dataclass annotations before the section validates
its ranges.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import tomllib
import typing
from pathlib import Path
from typing import Any

from crowdplan.config.presets import resolve_config_path
from crowdplan.config.schema import Config, ConfigValueError
from crowdplan.errors import CrowdplanError


class ConfigError(CrowdplanError):
    """A configuration problem, described in one line that names the key and the fix."""


def _suggest(key: str, options: typing.Iterable[str]) -> str:
    close = difflib.get_close_matches(key, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(sorted(options))})"


def _as_float(value: Any, key: str) -> float:
    """A finite float from a number or numeric string (NaN, +-inf and huge integers are refused)."""
    if isinstance(value, bool):
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"{key}: expected a number, got {_short(value)}") from None
    if math.isnan(out):
        raise ConfigError(f"{key}: NaN is not a valid value; give a finite number")
    if not math.isfinite(out):
        raise ConfigError(f"{key}: {_short(value)} is not a valid value; give a finite number")
    return out


def _as_int(value: Any, key: str) -> int:
    """An integer from an int, an integral float (``3.0``, ``1e3``) or a numeric string."""
    if isinstance(value, bool):
        raise ConfigError(f"{key}: expected an integer, got {value!r}")
    if isinstance(value, int):
        return value
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            pass
    try:
        as_float = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"{key}: expected an integer, got {_short(value)}") from None
    if not as_float.is_integer():
        raise ConfigError(f"{key}: expected an integer, got {_short(value)}")
    return int(as_float)


def _short(value: Any) -> str:
    """``repr`` of a user value, cut so one bad value cannot flood the one-line error."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _coerce(value: Any, annotation: Any, key: str) -> Any:
    """Check ``value`` against a field annotation, converting TOML/CLI forms."""
    origin = typing.get_origin(annotation)
    if origin is tuple:
        if isinstance(value, str):
            value = [v for v in value.replace("(", "").replace(")", "").split(",") if v.strip()]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: expected a list, got {_short(value)}")
        (item_type, *_rest) = typing.get_args(annotation)
        nested = typing.get_origin(item_type) is tuple
        for i, v in enumerate(value):
            if not nested and isinstance(v, (list, tuple)):
                raise ConfigError(
                    f"{key}[{i}]: expected a number, got the list {_short(v)}; give one flat list [a, b, ...]"
                )
        return tuple(_coerce(v, item_type, f"{key}[{i}]" if nested else key) for i, v in enumerate(value))
    if annotation is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "yes", "no"):
            return value.lower() in ("true", "1", "yes")
        raise ConfigError(f"{key}: expected true or false, got {_short(value)}")
    if annotation is int:
        return _as_int(value, key)
    if annotation is float:
        return _as_float(value, key)
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {_short(value)}")
        return value
    raise ConfigError(f"{key}: unsupported field type {annotation!r}")


def _build(cls: type, data: dict[str, Any], prefix: str) -> Any:
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        full = f"{prefix}{key}"
        if key not in known:
            from crowdplan.config.legacy import removed_key_hint  # old keys name their replacement

            hint = removed_key_hint(full)
            raise ConfigError(f"unknown config key {full!r}" + (f": {hint}" if hint else _suggest(key, known)))
        annotation = hints[key]
        if isinstance(annotation, type) and dataclasses.is_dataclass(annotation):  # a nested section
            if not isinstance(value, dict):
                raise ConfigError(f"{full}: expected a table of settings, got {_short(value)}")
            kwargs[key] = _build(annotation, value, f"{full}.")
        else:
            kwargs[key] = _coerce(value, annotation, full)
    try:
        return cls(**kwargs)
    except ConfigValueError as err:
        raise ConfigError(f"{prefix}{err}" if not str(err).startswith(prefix.rstrip(".")) else str(err)) from None


def config_from_dict(data: dict[str, Any]) -> Config:
    """Build a validated :class:`Config` from nested dictionaries (missing keys keep defaults)."""
    return _build(Config, data, "")


def config_to_dict(cfg: Any) -> dict[str, Any]:
    """Nested plain dictionaries (tuples become lists) of a config or section."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = config_to_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


def _parse_cli_value(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, RecursionError):  # not JSON, an integer past Python's digit limit, or absurdly nested
        return text


def apply_overrides(data: dict[str, Any], overrides: typing.Sequence[str]) -> dict[str, Any]:
    """Apply ``section.key=value`` strings to nested dictionaries (values parsed as JSON if they can be)."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not of the form section.key=value")
        path, raw = item.split("=", 1)
        parts = [p for p in path.strip().split(".") if p]
        if not parts:
            raise ConfigError(f"override {item!r} names no key")
        node = data
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {item!r}: {part!r} is not a section")
        node[parts[-1]] = _parse_cli_value(raw.strip())
    return data


def load_config(path: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Config:
    """Load a TOML file (or the defaults), apply overrides and validate."""
    data: dict[str, Any] = {}
    if path is not None:
        p = resolve_config_path(path)  # a bare name such as "paper" is a packaged preset
        if not p.is_file():
            what = "is a folder, not a file" if p.is_dir() else "does not exist"
            raise ConfigError(f"config file {str(p)!r} {what}")
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            raise ConfigError(f"config file {str(p)!r} is not UTF-8 text (a binary file?); give a TOML file") from None
        except OSError as err:
            raise ConfigError(f"cannot read config file {str(p)!r}: {err.strerror or err}") from None
        except (ValueError, RecursionError) as err:  # TOMLDecodeError, or an integer past the digit limit
            first = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise ConfigError(f"config file {str(p)!r} is not valid TOML: {first}") from None
    return config_from_dict(apply_overrides(data, overrides))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")


def to_toml(cfg: Config) -> str:
    """The configuration as TOML text (top-level scalars first, then one table per section)."""
    data = config_to_dict(cfg)
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, values in data.items():
        if isinstance(values, dict):
            lines.append(f"\n[{section}]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in values.items())
    return "\n".join(lines) + "\n"


def save_config(cfg: Config, path: str | Path) -> None:
    """Write the resolved configuration next to a run's results."""
    Path(path).write_text(to_toml(cfg))
