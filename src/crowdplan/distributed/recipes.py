"""A sweep's training stages and evaluation settings: the paper pipeline's, or the file's own.

Without ``[[train]]`` a sweep trains the paper pipeline (DVL, A2CMP taught by it, and
with ``ablation`` A2CMP without imitation), pruned to what the evaluated policies need.
With ``[[train]]`` it trains every stage listed, in order; a stage may be taught by an
earlier DVL stage (``teacher``) or start from an earlier A2CMP stage's weights
(``init_from``), which is how a curriculum (5, then 10, then 20 humans) becomes one
sweep. ``[[evaluate.settings]]`` evaluates every policy under several worlds (a
larger crowd, an invisible robot), each in its own ``eval-<name>/`` folder, so one
sweep regenerates a table whose columns are settings. For example::

    [[train]]                        # replaces the paper pipeline; every stage listed is trained
    name = "dvl"                     # its folder below seed<k>/, and its label in evaluate.policies
    algo = "dvl"                     # dvl | a2cmp
    set = []                         # this stage's overrides, after the sweep's
    [[train]]
    name = "a2cmp"
    algo = "a2cmp"
    teacher = "dvl"                  # imitates this seed's run of a DVL stage listed above
    [[train]]
    name = "a2cmp10"
    algo = "a2cmp"
    init_from = "a2cmp"              # RL from this seed's run of an A2CMP stage listed above
    set = ["sim.n_humans=10", "sim.circle_radius_m=5"]
    [[evaluate.settings]]            # each policy in each world, in seed<k>/eval-<name>/
    name = "10"
    set = ["sim.n_humans=10"]
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass

from crowdplan.errors import CrowdplanError

BASELINES = ("orca", "straight")  # evaluated without training
ALGOS = ("dvl", "a2cmp")
STAGE_KEYS = ("name", "algo", "set", "teacher", "init_from")
SETTING_KEYS = ("name", "set")
_RESERVED = ("eval", "tasks", "checkpoints", "config", "report", *BASELINES)
_STAGE_NAME = re.compile(rf"(?!(?:{'|'.join(_RESERVED)})$)[a-z][a-z0-9_]*(?<!_sampled)")
_SETTING_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


class SweepSpecError(CrowdplanError):
    """The sweep file is missing, malformed or asks for something impossible."""


@dataclass(frozen=True)
class TrainStage:
    """One training run per seed: its folder name, ``crowdplan train`` algorithm and overrides."""

    name: str
    algo: str
    overrides: tuple[str, ...] = ()
    teacher: str | None = None  # a DVL stage whose run demonstrates (A2CMP imitation)
    init_from: str | None = None  # an A2CMP stage whose weights RL starts from

    @property
    def needs(self) -> tuple[str, ...]:
        return tuple(s for s in (self.teacher, self.init_from) if s)


# The paper pipeline: the stages of a sweep file without [[train]].
PAPER_STAGES = (
    TrainStage("dvl", "dvl"),
    TrainStage("a2cmp", "a2cmp", teacher="dvl"),
    TrainStage("a2cmp_noil", "a2cmp", ("a2cmp.imitation=false",)),
)


@dataclass(frozen=True)
class EvalSetting:
    """A world every policy is evaluated in: the seed's config plus ``overrides``; "" is the config itself."""

    name: str = ""
    overrides: tuple[str, ...] = ()

    @property
    def folder(self) -> str:
        return f"eval-{self.name}" if self.name else "eval"


@dataclass(frozen=True)
class Evaluated:
    """An evaluated label: the stage whose run holds its model (None: a baseline), registry name and mode."""

    label: str
    stage: str | None
    policy: str
    mode: str = "greedy"


def evaluated(label: str, stages: dict[str, TrainStage]) -> Evaluated | None:
    """What a label in ``evaluate.policies`` means; ``<a2cmp stage>_sampled`` samples its actions."""
    if label in BASELINES:
        return Evaluated(label, None, label)
    if label in stages:
        return Evaluated(label, label, stages[label].algo)
    base = label.removesuffix("_sampled")
    if base != label and stages.get(base, TrainStage("", "dvl")).algo == "a2cmp":
        return Evaluated(label, base, "a2cmp", "sample")
    return None


def _strings(value, key: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SweepSpecError(f"sweep key {key!r} must be a list of 'section.key=value' strings, got {value!r}")
    return tuple(value)


def _table_list(value, key: str, example: str) -> list[dict]:
    if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
        raise SweepSpecError(f"sweep key {key!r} must be a list of tables, e.g. {example}")
    return value


def unknown_key(key: str, known: tuple[str, ...], where: str) -> SweepSpecError:
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
    hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(known)}"
    return SweepSpecError(f"unknown sweep key {where}{key!r} ({hint})")


def _unknown_keys(entry: dict, known: tuple[str, ...], where: str) -> None:
    for key in entry:
        if key not in known:
            raise unknown_key(key, known, where)


def _named(value, key: str, example: str, known: tuple[str, ...], pattern: re.Pattern, rule: str):
    """(name, table) of each entry of a list of named tables: known keys, and names that fit and differ."""
    out: dict[str, dict] = {}
    for k, entry in enumerate(_table_list(value, key, example)):
        _unknown_keys(entry, known, f"{key}[{k}].")
        name = entry.get("name")
        if not isinstance(name, str) or not pattern.fullmatch(name) or name in out:
            raise SweepSpecError(f"{key}[{k}].name must be a unique name of {rule}, got {name!r}")
        out[name] = entry
    return list(out.items())


def parse_stages(value) -> tuple[TrainStage, ...]:
    """The ``[[train]]`` stages, checked: unique names, known algorithms, teachers and starts declared above."""
    rule = f"lower-case letters, digits and '_' (not {', '.join(_RESERVED)}, nor ending in '_sampled')"
    out: dict[str, TrainStage] = {}
    for name, entry in _named(value, "train", '[[train]] name = "dvl" algo = "dvl"', STAGE_KEYS, _STAGE_NAME, rule):
        algo = entry.get("algo")
        if algo not in ALGOS:
            raise SweepSpecError(f"train stage {name!r}: algo must be one of {', '.join(ALGOS)}, got {algo!r}")
        stage = TrainStage(
            name,
            algo,
            _strings(entry.get("set", []), f"train.{name}.set"),
            entry.get("teacher"),
            entry.get("init_from"),
        )
        for key, want in (("teacher", "dvl"), ("init_from", "a2cmp")):
            ref = getattr(stage, key)
            if ref is None:
                continue
            if algo != "a2cmp":
                raise SweepSpecError(f"train stage {name!r}: {key} is for A2CMP stages; drop it")
            if ref not in out or out[ref].algo != want:
                raise SweepSpecError(f"train stage {name!r}: {key} = {ref!r} must name a {want} stage listed above it")
        if stage.teacher and stage.init_from:
            raise SweepSpecError(f"train stage {name!r}: a warm start (init_from) has no teacher; keep one of them")
        out[name] = stage
    return tuple(out.values())


def parse_settings(value) -> tuple[EvalSetting, ...]:
    """The ``[[evaluate.settings]]`` worlds, checked: unique folder-safe names."""
    if value is None:
        return (EvalSetting(),)
    example = '[[evaluate.settings]] name = "10" set = ["sim.n_humans=10"]'
    rule = "letters, digits, '_', '.' or '-'"
    return tuple(
        EvalSetting(name, _strings(entry.get("set", []), f"evaluate.settings.{name}.set"))
        for name, entry in _named(value, "evaluate.settings", example, SETTING_KEYS, _SETTING_NAME, rule)
    )
