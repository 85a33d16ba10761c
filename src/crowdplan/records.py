"""Episode records on disk: one compressed ``.npz`` holding many episodes and the config that made them.

Figures and animations are drawn from these files, never from a live env, so a
result can be looked at again (or by someone else) without re-running it.

Layout. Episodes have different lengths (and could have different crowds), so
each per-episode array field is stored *ragged*: the arrays of all episodes
flattened and concatenated into one 1-D ``<field>_data`` array, plus a
``<field>_shape`` table (one row of dimensions per episode). That keeps the file
to a few dozen numpy arrays whatever the number of episodes, and it loads with
``allow_pickle=False`` (no code runs when a file is opened). Everything that is
not an array - case, outcome, times, the names of reward terms and extras - is
JSON text; the configuration is TOML text parsed back through the validating
config loader.
"""

from __future__ import annotations

import json
import os
import tomllib
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crowdplan.config import Config, config_from_dict
from crowdplan.config.legacy import migrate
from crowdplan.config.loader import to_toml
from crowdplan.errors import CrowdplanError
from crowdplan.rollout import Case, EpisodeRecord
from crowdplan.types import Outcome

FORMAT = "crowdplan-records"
VERSION = 1
_FIELDS = ("robot", "humans", "human_goals", "velocities", "action_index", "rewards", "min_separation_m")


class RecordsError(CrowdplanError):
    """A records file is missing, corrupt, of another kind or of an unknown version."""


def _pack(arrays: Sequence[np.ndarray], what: str) -> tuple[np.ndarray, np.ndarray]:
    """Ragged storage: (flat concatenation, per-array shapes)."""
    arrays = [np.asarray(a) for a in arrays]
    for a in arrays:
        if a.dtype.kind in "OUSV":
            raise RecordsError(f"cannot store {what!r}: its arrays must be numeric, got dtype {a.dtype}")
    ndims = {a.ndim for a in arrays}
    if len(ndims) > 1:
        raise RecordsError(f"cannot store {what!r}: its arrays have different numbers of dimensions {sorted(ndims)}")
    dtype = np.result_type(*arrays)
    flat = np.concatenate([a.ravel() for a in arrays]).astype(dtype, copy=False)
    shapes = np.array([a.shape for a in arrays], dtype=np.int64).reshape(len(arrays), -1)
    return flat, shapes


def _unpack(flat: np.ndarray, shapes: np.ndarray) -> list[np.ndarray]:
    sizes = np.prod(shapes, axis=1, dtype=np.int64) if shapes.shape[1] else np.ones(len(shapes), dtype=np.int64)
    if flat.ndim != 1 or int(sizes.sum()) != flat.size:
        raise ValueError("array data does not match its shape table")
    ends = np.cumsum(sizes)
    return [flat[e - s : e].reshape(shape) for s, e, shape in zip(sizes, ends, shapes.tolist(), strict=True)]


def save_records(records: Sequence[EpisodeRecord], path: str | Path, cfg: Config) -> Path:
    """Write episodes and their configuration to one ``.npz`` file (written whole, then renamed into place).

    Args:
        records: the episodes, e.g. ``EvaluationResult.records``.
        path: the file to write; its name is used as given (no suffix is added).
        cfg: the configuration the episodes ran under (saved as TOML text).

    Returns:
        The path written.
    """
    path = Path(path)
    if not records:
        raise RecordsError(f"no episodes to save to {str(path)!r}")
    arrays: dict[str, np.ndarray] = {}
    for name in _FIELDS:
        arrays[f"{name}_data"], arrays[f"{name}_shape"] = _pack([getattr(r, name) for r in records], name)
    if any(len(r.obstacle_segments) for r in records):  # issue 17; files of open scenes stay as they were
        arrays["obstacle_segments_data"], arrays["obstacle_segments_shape"] = _pack(
            [r.obstacle_segments for r in records], "obstacle_segments"
        )
    names = {
        "terms": sorted({k for r in records for k in r.reward_terms}),
        "extras": sorted({k for r in records for k in r.extras}),
    }
    for group, attr in (("terms", "reward_terms"), ("extras", "extras")):
        for j, key in enumerate(names[group]):
            owners = [i for i, r in enumerate(records) if key in getattr(r, attr)]
            flat, shapes = _pack([getattr(records[i], attr)[key] for i in owners], f"{attr}[{key!r}]")
            arrays[f"{group}{j}_data"], arrays[f"{group}{j}_shape"] = flat, shapes
            arrays[f"{group}{j}_owner"] = np.asarray(owners, dtype=np.int64)
    episodes = [
        {
            "phase": r.case.phase,
            "index": r.case.index,
            "seed": r.case.seed,
            "outcome": r.outcome.name,
            "time_s": r.time_s,
            "time_step_s": r.time_step_s,
        }
        for r in records
    ]
    meta = {"format": FORMAT, "version": VERSION, "episodes": episodes, **names}
    arrays["meta_json"] = np.array(json.dumps(meta))
    arrays["config_toml"] = np.array(to_toml(cfg))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub reads ** as allow_pickle
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def load_records(path: str | Path) -> tuple[list[EpisodeRecord], Config]:
    """Read a file written by :func:`save_records`: ``(records, config)``.

    Raises:
        RecordsError: the file is missing, not a crowdplan records file, corrupt or of a newer version.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordsError(
            f"records file {str(path)!r} does not exist (write one with crowdplan evaluate --records FILE)"
        )
    bad = f"{str(path)!r} is not a crowdplan records file"
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
        # numpy reads a non-archive as a possible pickle and suggests unpickling it; never pass that advice on.
        detail = "not an .npz archive" if "pickle" in str(err) else _short(err)
        raise RecordsError(f"{bad} ({detail})") from None
    try:
        meta = json.loads(str(arrays["meta_json"]))
        if meta.get("format") != FORMAT:
            raise RecordsError(f"{bad} (format {meta.get('format')!r})")
        if meta.get("version") != VERSION:
            raise RecordsError(
                f"{str(path)!r} is records format version {meta.get('version')}; "
                f"this crowdplan reads version {VERSION} (upgrade crowdplan)"
            )
        cfg = config_from_dict(migrate(tomllib.loads(str(arrays["config_toml"])), f"records {str(path)!r}"))
        records = _rebuild(arrays, meta)
    except RecordsError:
        raise
    except CrowdplanError as err:
        raise RecordsError(f"{str(path)!r}: its stored configuration is not valid here: {err}") from None
    except (KeyError, ValueError, TypeError, IndexError, json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise RecordsError(f"{bad} or it is corrupt ({_short(err)})") from None
    return records, cfg


def _rebuild(arrays: dict[str, np.ndarray], meta: dict) -> list[EpisodeRecord]:
    episodes = meta["episodes"]
    fields = {name: _unpack(arrays[f"{name}_data"], arrays[f"{name}_shape"]) for name in _FIELDS}
    if any(len(v) != len(episodes) for v in fields.values()):
        raise ValueError("episode count does not match the stored arrays")
    if "obstacle_segments_data" in arrays:
        obstacles = _unpack(arrays["obstacle_segments_data"], arrays["obstacle_segments_shape"])
    else:
        obstacles = [np.zeros((0, 2, 2)) for _ in episodes]
    per: dict[str, list[dict[str, np.ndarray]]] = {}
    for group in ("terms", "extras"):
        per[group] = [{} for _ in episodes]
        for j, key in enumerate(meta[group]):
            values = _unpack(arrays[f"{group}{j}_data"], arrays[f"{group}{j}_shape"])
            for owner, value in zip(arrays[f"{group}{j}_owner"].tolist(), values, strict=True):
                per[group][owner][key] = value
    return [
        EpisodeRecord(
            case=Case(str(ep["phase"]), int(ep["index"]), int(ep["seed"])),
            **{name: fields[name][i] for name in _FIELDS},
            reward_terms=per["terms"][i],
            outcome=Outcome[ep["outcome"]],
            time_s=float(ep["time_s"]),
            time_step_s=float(ep["time_step_s"]),
            extras=per["extras"][i],
            obstacle_segments=obstacles[i],
        )
        for i, ep in enumerate(episodes)
    ]


def _short(err: BaseException) -> str:
    text = str(err).splitlines()[0] if str(err) else type(err).__name__
    return text[:160]
