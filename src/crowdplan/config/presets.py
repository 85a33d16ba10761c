"""Named presets: ``--config paper`` means the packaged ``configs/paper.toml``.

A preset is a small TOML file shipped in the package, so "what the paper wrote"
(``paper``), "Table 2's A2CMP numbers" (``table2``) and "just check it runs"
(``quick``) are one flag away from crowdplan's defaults.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from crowdplan.errors import CrowdplanError

PRESETS_DIR = Path(str(resources.files("crowdplan") / "configs"))


class PresetError(CrowdplanError):
    """A bare ``--config`` name that is neither a file nor a preset."""


def preset_names() -> list[str]:
    """The packaged presets, sorted."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.toml"))


def resolve_config_path(path: str | Path) -> Path:
    """The file a ``--config`` value means: an existing file, else the preset of that bare name.

    Anything that looks like a path (a folder part or a suffix) is returned as given, so the
    loader reports a missing file as such.
    """
    p = Path(path)
    if p.is_file() or p.suffix or p.name != str(path):
        return p
    preset = PRESETS_DIR / f"{p.name}.toml"
    if preset.is_file():
        return preset
    raise PresetError(f"no config file or preset named {str(path)!r}; presets: {', '.join(preset_names())}")
