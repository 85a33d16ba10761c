"""Every config key is a promise: documented in docs/config.md with its default, and named by a test."""

import dataclasses
import json
import re
from pathlib import Path

from crowdplan.config.schema import Config

ROOT = Path(__file__).resolve().parents[2]
ROW = re.compile(r"^\| `([a-z0-9_.]+)` \| `([^`]*)` \| (.+) \|$")


def leaf_keys() -> dict[str, object]:
    """Dotted key -> default, walking the schema (sections are dataclass fields of Config)."""
    out: dict[str, object] = {}
    cfg = Config()
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            out.update({f"{f.name}.{g.name}": getattr(value, g.name) for g in dataclasses.fields(value)})
        else:
            out[f.name] = value
    return out


def test_docs_config_lists_exactly_the_schema_keys_with_their_defaults():
    rows = {}
    for line in (ROOT / "docs" / "config.md").read_text().splitlines():
        m = ROW.match(line)
        if m:
            rows[m.group(1)] = json.loads(m.group(2))
    keys = leaf_keys()
    assert sorted(rows) == sorted(keys)
    for key, default in keys.items():
        expected = list(default) if isinstance(default, tuple) else default
        assert rows[key] == expected, key


def test_every_key_is_named_by_a_test():
    here = Path(__file__).resolve()
    text = "".join(p.read_text() for p in (ROOT / "tests").rglob("*.py") if p.resolve() != here)
    unnamed = [k for k in leaf_keys() if k not in text]
    assert not unnamed, f"config keys no test names: {unnamed}"
