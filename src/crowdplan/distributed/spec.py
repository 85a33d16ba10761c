"""The sweep file: a grid over seeds and config overrides, read and checked before any work starts.

Example (every key is optional except ``seeds``)::

    config = "quick"                 # base settings: a preset name or a TOML path relative to this file
    seeds = [0, 1, 2]
    set = ["sim.n_humans=5"]         # overrides for every run
    ablation = false                 # also train A2CMP without imitation (evaluated as a2cmp_noil)
    retries = 3                      # Ray retries of a task whose worker died
    summaries = "../docs/data/sweeps/x"   # also one summary file per policy and seed (crowdplan results)
    variant_folder = true            # false: runs in <out>/seed<k> (no grid; crowdplan reproduce --seeds)

    [grid]                           # every combination is one variant, each trained with every seed
    "sim.robot_visible" = [true, false]

    [evaluate]
    policies = ["orca", "dvl", "a2cmp"]
    episodes = 500
    phase = "test"
    shards = 1                       # case ranges per policy, each its own task
    nearest = []                     # fixed-input models that read the nearest humans of a larger crowd

    [report]                         # also each seed's HTML report, as crowdplan reproduce writes it
    animations = 2
    max_frames = 80

``[[train]]`` stages and ``[[evaluate.settings]]`` of one's own: see crowdplan.distributed.recipes.
"""

from __future__ import annotations

import itertools
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

from crowdplan.config import Config, load_config
from crowdplan.distributed.recipes import (
    BASELINES,
    PAPER_STAGES,
    EvalSetting,
    Evaluated,
    SweepSpecError,
    TrainStage,
    evaluated,
    parse_settings,
    parse_stages,
    unknown_key,
)

TOP_KEYS = (
    "config",
    "seeds",
    "set",
    "ablation",
    "retries",
    "grid",
    "evaluate",
    "summaries",
    "variant_folder",
    "report",
    "train",
)
EVAL_KEYS = ("policies", "episodes", "phase", "shards", "settings", "nearest")
REPORT_KEYS = ("animations", "max_frames")
__all__ = ["SweepSpec", "SweepSpecError", "Variant", "load_sweep", "parse_sweep"]


@dataclass(frozen=True)
class Variant:
    """One combination of the grid: a folder name and its config overrides."""

    name: str
    overrides: tuple[str, ...]


@dataclass(frozen=True)
class SweepSpec:
    config: Path | None
    seeds: tuple[int, ...]
    overrides: tuple[str, ...]
    grid: tuple[tuple[str, tuple], ...]
    ablation: bool
    retries: int
    policies: tuple[str, ...]
    episodes: int
    phase: str
    shards: int
    text: str  # the file as written, kept in the sweep folder so --resume can tell it has not changed
    source: str = ""  # the sweep file's path as given, named in the summary files' command
    summaries: Path | None = None
    variant_folder: bool = True
    report: tuple[int, int] | None = None  # (animations, max_frames) of each seed's report
    train: tuple[TrainStage, ...] = ()  # the file's [[train]] stages; () is the paper pipeline
    settings: tuple[EvalSetting, ...] = (EvalSetting(),)
    nearest: tuple[str, ...] = ()  # labels built with crowd="nearest"

    def variant_dir(self, variant: Variant) -> str:
        """The folder of a variant's seeds below the sweep folder ("." without variant folders)."""
        return variant.name if self.variant_folder else "."

    def variants(self) -> list[Variant]:
        if not self.grid:
            return [Variant("base", ())]
        keys = [k for k, _ in self.grid]
        out = []
        for values in itertools.product(*(v for _, v in self.grid)):
            overrides = tuple(f"{k}={json.dumps(v)}" for k, v in zip(keys, values, strict=True))
            name = ",".join(
                f"{k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in zip(keys, values, strict=True)
            )
            out.append(Variant(name.replace("/", "_"), overrides))
        return out

    def stage_table(self) -> dict[str, TrainStage]:
        return {s.name: s for s in (self.train or PAPER_STAGES)}

    def stage(self, name: str) -> TrainStage:
        return self.stage_table()[name]

    def evaluated(self, label: str) -> Evaluated:
        found = evaluated(label, self.stage_table())
        assert found is not None, label  # parse_sweep checked every label
        return found

    def run_config(self, variant: Variant, seed: int, stage: str | None = None, init_from: str = "") -> Config:
        """The resolved config of one seed (``stage``: of that training run, with its overrides and start)."""
        extra = list(self.stage(stage).overrides) if stage else []
        if init_from:
            extra.append(f"a2cmp.init_from={json.dumps(init_from)}")
        return load_config(self.config, [*self.overrides, *variant.overrides, f"seed={seed}", *extra])

    def eval_config(self, variant: Variant, seed: int, setting: EvalSetting) -> Config:
        """The world a setting evaluates in: the seed's config plus the setting's overrides."""
        return load_config(self.config, [*self.overrides, *variant.overrides, f"seed={seed}", *setting.overrides])

    def stages(self) -> list[str]:
        """The training stages to run, in dependency order: every [[train]] stage, or what the policies need."""
        if self.train:
            return [s.name for s in self.train]
        need = {self.evaluated(p).stage for p in self.policies} - {None}
        if "a2cmp" in need:
            need.add("dvl")  # A2CMP imitates this seed's DVL
        return [s.name for s in PAPER_STAGES if s.name in need]


def _int_list(value, key: str, minimum: int) -> tuple[int, ...]:
    if not isinstance(value, list) or not value or not all(type(v) is int and v >= minimum for v in value):
        raise SweepSpecError(f"sweep key {key!r} must be a non-empty list of integers >= {minimum}, got {value!r}")
    if len(set(value)) != len(value):
        raise SweepSpecError(f"sweep key {key!r} lists a value twice: {value!r}")
    return tuple(value)


def _int(value, key: str, minimum: int) -> int:
    if type(value) is not int or value < minimum:
        raise SweepSpecError(f"sweep key {key!r} must be an integer >= {minimum}, got {value!r}")
    return value


def _base_config(value, sweep_file: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise SweepSpecError(f"sweep key 'config' must be a preset name or a TOML path, got {value!r}")
    path = sweep_file.parent / value
    if path.is_file():
        return path.resolve()
    if Path(value).name == value and not Path(value).suffix:
        from crowdplan.config.presets import PresetError, resolve_config_path

        try:
            return resolve_config_path(value)
        except PresetError:
            pass
    raise SweepSpecError(f"sweep key 'config': {value!r} is neither a file next to the sweep file nor a preset")


def _report(value) -> tuple[int, int] | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise SweepSpecError("sweep key 'report' must be a table, e.g. [report] animations = 2")
    for key in value:
        if key not in REPORT_KEYS:
            raise unknown_key(key, REPORT_KEYS, "report.")
    return _int(value.get("animations", 2), "report.animations", 0), _int(
        value.get("max_frames", 80), "report.max_frames", 2
    )


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file, including every run's config, so mistakes surface before training."""
    path = Path(path)
    if not path.is_file():
        raise SweepSpecError(f"sweep file {str(path)!r} does not exist")
    text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SweepSpecError(f"sweep file {str(path)!r} is not valid TOML: {err}") from None
    return parse_sweep(data, path, text)


def parse_sweep(data: dict, path: Path, text: str = "") -> SweepSpec:
    for key in data:
        if key not in TOP_KEYS:
            raise unknown_key(key, TOP_KEYS, "")
    ev = data.get("evaluate", {})
    if not isinstance(ev, dict):
        raise SweepSpecError("sweep key 'evaluate' must be a table")
    for key in ev:
        if key not in EVAL_KEYS:
            raise unknown_key(key, EVAL_KEYS, "evaluate.")
    if "seeds" not in data:
        raise SweepSpecError("the sweep file names no seeds; add e.g. seeds = [0, 1]")
    overrides = data.get("set", [])
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise SweepSpecError(f"sweep key 'set' must be a list of 'section.key=value' strings, got {overrides!r}")
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise SweepSpecError("sweep key 'grid' must be a table of non-empty lists, e.g. \"sim.n_humans\" = [5, 10]")
    train = parse_stages(data["train"]) if "train" in data else ()
    table = {s.name: s for s in (train or PAPER_STAGES)}
    default = ["orca", *table] if train else ["orca", "dvl", "a2cmp"]
    policies = ev.get("policies", default)
    if not isinstance(policies, list) or not policies:
        raise SweepSpecError(f"sweep key 'evaluate.policies' must be a non-empty list, got {policies!r}")
    for p in policies:
        if not isinstance(p, str) or evaluated(p, table) is None:
            known = [*BASELINES, *table, *(f"{n}_sampled" for n, s in table.items() if s.algo == "a2cmp")]
            raise SweepSpecError(f"sweep cannot evaluate policy {p!r}; choose from {', '.join(known)}")
    ablation = data.get("ablation", False)
    if not isinstance(ablation, bool):
        raise SweepSpecError(f"sweep key 'ablation' must be true or false, got {ablation!r}")
    if ablation and train:
        raise SweepSpecError(
            "ablation = true adds the paper pipeline's A2CMP without imitation; with [[train]], list it as a "
            'stage with set = ["a2cmp.imitation=false"]'
        )
    if ablation and "a2cmp_noil" not in policies:
        policies = [*policies, "a2cmp_noil"]
    if "a2cmp_noil" in policies and not ablation:
        raise SweepSpecError("evaluating 'a2cmp_noil' needs ablation = true in the sweep file")
    phase = ev.get("phase", "test")
    if phase not in ("test", "val"):
        raise SweepSpecError(f"sweep key 'evaluate.phase' must be 'test' or 'val', got {phase!r}")
    variant_folder = data.get("variant_folder", True)
    if not isinstance(variant_folder, bool):
        raise SweepSpecError(f"sweep key 'variant_folder' must be true or false, got {variant_folder!r}")
    if not variant_folder and grid:
        raise SweepSpecError("variant_folder = false puts every run in <out>/seed<k>; a sweep with a [grid] needs it")
    nearest = ev.get("nearest", [])
    if not isinstance(nearest, list) or not all(n in policies for n in nearest):
        raise SweepSpecError(f"sweep key 'evaluate.nearest' must list evaluated policies, got {nearest!r}")
    settings = parse_settings(ev.get("settings"))
    if "report" in data and (train or settings[0].name):
        raise SweepSpecError(
            "a [report] is the paper pipeline's page of each seed's eval/ folder; drop it, or drop "
            "[[train]] and [[evaluate.settings]]"
        )
    summaries = data.get("summaries")
    if summaries is not None and (not isinstance(summaries, str) or not summaries):
        raise SweepSpecError(f"sweep key 'summaries' must be a folder path, got {summaries!r}")
    spec = SweepSpec(
        config=_base_config(data["config"], path) if "config" in data else None,
        seeds=_int_list(data["seeds"], "seeds", 0),
        overrides=tuple(overrides),
        grid=tuple((k, tuple(v)) for k, v in grid.items()),
        ablation=ablation,
        retries=_int(data.get("retries", 3), "retries", 0),
        policies=tuple(dict.fromkeys(policies)),
        episodes=_int(ev.get("episodes", 500), "evaluate.episodes", 1),
        phase=phase,
        shards=_int(ev.get("shards", 1), "evaluate.shards", 1),
        text=text,
        source=str(path),
        summaries=(path.parent / summaries).resolve() if summaries else None,
        variant_folder=variant_folder,
        report=_report(data.get("report")),
        train=train,
        settings=settings,
        nearest=tuple(nearest),
    )
    for variant in spec.variants():  # every run's config must load: one-line errors now, not hours later
        seed = spec.seeds[0]
        spec.run_config(variant, seed)
        for name in spec.stages():
            stage = spec.stage(name)
            cfg = spec.run_config(variant, seed, name, init_from=stage.init_from or "")
            if stage.algo == "a2cmp" and cfg.a2cmp.imitation and not stage.needs:
                raise SweepSpecError(
                    f'train stage {name!r} imitates a DVL: add teacher = "<a dvl stage>", '
                    'init_from = "<an a2cmp stage>", or set a2cmp.imitation=false'
                )
        for setting in spec.settings:
            spec.eval_config(variant, seed, setting)
    return spec
