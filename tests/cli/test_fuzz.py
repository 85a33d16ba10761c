"""Property-based fuzzing of the CLI and the config loader: success or one ``crowdplan:`` error line, nothing else.

Random commands, flags, values (NaN, +-inf, huge, negative, wrong types, junk text) and
paths (missing, a file where a folder belongs, a folder where a file belongs, binary
files) go through ``crowdplan.cli.main.main`` in-process. Every outcome must be exit 0,
or exit 2 whose last stderr line is ``crowdplan: error: ...``; never a traceback, and
never a hang (each example runs under an alarm).

Cost stays tiny: episodes still run for real (policies, simulator, outputs), but each is
cut to its first 2 cases and 3 steps, and resolutions are drawn from small values.
``pytest -m fuzz`` runs the long version.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import shutil
import signal
import tempfile
import typing
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crowdplan.config import Config, ConfigError, config_from_dict, load_config
from crowdplan.records import save_records

CI_EXAMPLES = 40
LONG_EXAMPLES = 1500
ALARM_S = 60  # an example taking longer than this is a hang

SECTION_TYPES = {k: t for k, t in typing.get_type_hints(Config).items() if dataclasses.is_dataclass(t)}
KEYS = ["seed", *(f"{s}.{f.name}" for s, cls in SECTION_TYPES.items() for f in dataclasses.fields(cls))]

NASTY = st.sampled_from(
    [
        "0",
        "-0",
        "-1",
        "1",
        "2",
        "3",
        "500",
        "501",
        "0.5",
        "2.5",
        "1e-6",
        "1e400",
        "-1e400",
        "1e12",
        "Infinity",
        "-Infinity",
        "NaN",
        "nan",
        "inf",
        "-inf",
        "99999999999999999999",
        "1" * 5000,
        "true",
        "false",
        "null",
        "[]",
        "[1]",
        "[0]",
        "[-1, 2]",
        "[1e400]",
        "{}",
        '{"a": 1}',
        '"x"',
        "abc",
        "",
        " ",
        "é",
        "[" * 3000,
        "0x10",
        "1_000",
    ]
)
VALUES = st.one_of(
    NASTY,
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=8),
)
BAD_COUNT = st.sampled_from(["0", "-1", "nan", "inf", "abc", "", "1e3", "100000", "99999999999999999999"])
SMALL = st.one_of(st.sampled_from(["1", "2", "3"]), BAD_COUNT)  # half of them valid, so later stages run too
DPI = st.sampled_from(["10", "20", "0", "-1", "nan", "abc", "100000"])
PATHS = st.sampled_from(
    [
        "missing.csv",
        "missing/deeper/x.csv",
        "afile",
        "afile/x.png",
        "adir",
        "adir/new/x.png",
        "binary.bin",
        "good.toml",
        "bad.toml",
        "records.npz",
        "x.xyz",
        "x.png",
        "x.svg",
        "x.gif",
        "x.npz",
        "run",
        "",
        ".",
    ]
)
POLICIES = st.sampled_from(["orca", "straight", "dvl", "sarl", "a2cmp", "a2cmp_attention", "rrt", ""])
MODELS = st.one_of(PATHS, st.sampled_from(["dvl", "sarl", "a2cmp_attention", "dvl_unicycle", "no_such_weights"]))


def _flag(name: str, values: st.SearchStrategy) -> st.SearchStrategy:
    return values.map(lambda v: [name, v])


def _switch(name: str) -> st.SearchStrategy:
    return st.just([name])


CONFIG_FLAGS = [
    _flag("--config", PATHS),
    st.tuples(st.one_of(st.sampled_from(KEYS), st.text(max_size=12)), VALUES).map(lambda kv: ["--set", "=".join(kv)]),
    st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: ["--set", "=".join(kv)]),
    _flag("--set", VALUES),
    _flag("--humans", SMALL),
    _flag("--scenario", st.sampled_from(["circle_crossing", "square_crossing", "maze"])),
    _switch("--unicycle"),
    _switch("--visible"),
    _switch("--invisible"),
]
COMMANDS = {
    "evaluate": [
        _flag("--policy", POLICIES),
        _flag("--model", MODELS),
        _flag("--episodes", st.one_of(SMALL, VALUES)),
        _flag("--phase", st.sampled_from(["test", "val", "train", "x"])),
        _switch("--sample"),
        _switch("--nearest-n"),
        _flag("--batch", SMALL),
        _switch("--json"),
        _flag("--csv", PATHS),
        _flag("--records", PATHS),
        *CONFIG_FLAGS,
    ],
    "render": [
        _flag("--policy", POLICIES),
        _flag("--model", MODELS),
        _flag("--case", SMALL),
        _flag("--cases", VALUES),
        _flag("--phase", st.sampled_from(["test", "val", "train"])),
        _flag("--records", PATHS),
        _flag("--out", PATHS),
        _switch("--scenario-figure"),
        _flag("--animate", PATHS),
        _flag("--overlay", st.sampled_from(["auto", "none", "action_values", "action_probs", "heat"])),
        _flag("--label-every", SMALL),
        _flag("--dpi", DPI),
        _flag("--fps", SMALL),
        _flag("--stride", SMALL),
        _switch("--sample"),
        _flag("--save-records", PATHS),
        *CONFIG_FLAGS,
    ],
    "plot": [
        _flag("--out", PATHS),
        _flag("--window", SMALL),
        _flag("--tolerance", st.one_of(st.sampled_from(["0.1", "0.5", "1"]), SMALL)),
        _flag("--labels", VALUES),
        _flag("--dpi", DPI),
    ],
    "report": [
        _flag("--out", PATHS),
        _flag("--cases", SMALL),
        _flag("--animations", SMALL),
        _flag("--window", SMALL),
        _flag("--dpi", DPI),
        _flag("--max-frames", SMALL),
    ],
}


POSITIONALS = {
    "plot": st.lists(PATHS, min_size=1, max_size=2),
    # never a real run folder for report: drawing a whole report is tested elsewhere
    "report": st.sampled_from(["missing", "afile", "adir", "binary.bin", ""]).map(lambda p: [p]),
}


@st.composite
def argv(draw) -> list[str]:
    command = draw(st.sampled_from(sorted(COMMANDS)))
    flags = draw(st.lists(st.one_of(COMMANDS[command]), max_size=6))
    out = [command, *draw(POSITIONALS.get(command, st.just([])))]
    for f in flags:
        out += f
    if draw(st.integers(0, 9)) == 0:  # now and then a stray token
        out.append(draw(st.sampled_from(["--help", "--nope", "-x", "--", "--episodes"])))
    return out


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """Files the random paths point at; copied fresh for every example (commands may overwrite them)."""
    from crowdplan.policies.orca import OrcaPolicy
    from crowdplan.rollout import cases_for, run_episodes

    root = tmp_path_factory.mktemp("fuzz_template")
    (root / "afile").write_text("not a folder\n")
    (root / "adir").mkdir()
    (root / "binary.bin").write_bytes(bytes(range(256)) * 4)
    (root / "good.toml").write_text("[sim]\nn_humans = 2\ntime_limit_s = 2.0\n")
    (root / "bad.toml").write_text("[sim\nn_humans = = 2\n")
    cfg = load_config(None, ["sim.n_humans=2", "sim.time_limit_s=1.0"])
    save_records(
        run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 2), np.random.default_rng(0)),
        root / "records.npz",
        cfg,
    )
    run = root / "run"
    run.mkdir()
    (run / "run.json").write_text('{"algo": "dvl"}')
    (run / "metrics.jsonl").write_text(
        "".join(f'{{"episode": {i}, "reward": 0.5, "outcome": "success", "time_s": 9.0}}\n' for i in range(1, 21))
    )
    return root


@pytest.fixture(scope="module")
def cheap_episodes():
    """Real episodes, cut to 2 cases of 3 steps whatever the command asked for."""
    import crowdplan.evaluation.runner as runner
    import crowdplan.rollout as rollout

    real = rollout.run_episodes

    def cheap(cfg, policy, cases, rng, *args, **kwargs):
        sim = dataclasses.replace(cfg.sim, time_limit_s=min(cfg.sim.time_limit_s, 3 * cfg.sim.time_step_s))
        return real(dataclasses.replace(cfg, sim=sim), policy, list(cases)[:2], rng, *args, **kwargs)

    patch = pytest.MonkeyPatch()
    patch.setattr(rollout, "run_episodes", cheap)
    patch.setattr(runner, "run_episodes", cheap)
    yield
    patch.undo()


class Hang(Exception):
    pass


def _alarm(_signum, _frame):
    raise Hang(f"no result within {ALARM_S} s")


def check_cli(args: list[str], template: Path) -> None:
    from crowdplan.cli.main import main

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "w"
        shutil.copytree(template, work)
        err, out = io.StringIO(), io.StringIO()
        old_dir, old_handler = os.getcwd(), signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(ALARM_S)
        try:
            os.chdir(work)
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                try:
                    code = main(args)
                except SystemExit as stop:  # argparse: usage errors exit 2, --help exits 0
                    code = stop.code
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old_handler)
            os.chdir(old_dir)
    text = err.getvalue()
    assert "Traceback" not in text, (args, text)
    assert code in (0, 2), (args, code, text[-500:])
    if code == 2:
        lines = [line for line in text.replace("\r", "\n").splitlines() if line.strip()]
        assert lines and lines[-1].startswith("crowdplan: error: "), (args, text[-500:])
        assert sum(line.startswith("crowdplan: error: ") for line in lines) == 1, (args, text[-500:])


# No example database: nothing is written into the checkout; a failure prints its example instead.
FUZZ_SETTINGS = {
    "deadline": None,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}


@settings(max_examples=CI_EXAMPLES, **FUZZ_SETTINGS)
@given(args=argv())
def test_cli_fuzz(args, template, cheap_episodes):
    check_cli(args, template)


@pytest.mark.fuzz
@settings(max_examples=LONG_EXAMPLES, **FUZZ_SETTINGS)
@given(args=argv())
def test_cli_fuzz_long(args, template, cheap_episodes):
    check_cli(args, template)


# -- the config loader on its own: many more examples, no episodes ---------------------------

TOML_VALUES = st.one_of(
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=6),
    st.lists(st.integers(-5, 10**6), max_size=4),
    st.just({}),
)


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return (
            "nan" if value != value else ("inf" if value == float("inf") else "-inf" if value < -1e308 else repr(value))
        )
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(map(_toml, value)) + "]"
    if isinstance(value, dict):
        return "{}"
    return str(value)


@st.composite
def toml_documents(draw) -> str:
    tables: dict[str, list[str]] = {}
    for key in draw(st.lists(st.sampled_from(KEYS), max_size=6, unique=True)):
        section, _, name = key.rpartition(".")
        tables.setdefault(section, []).append(f"{name} = {_toml(draw(TOML_VALUES))}")
    top = tables.pop("", [])
    return "\n".join([*top, *(f"[{s}]\n" + "\n".join(body) for s, body in tables.items())]) + "\n"


def check_loader(load) -> None:
    try:
        cfg = load()
    except ConfigError as err:
        assert str(err) and "\n" not in str(err), str(err)
    else:
        assert isinstance(cfg, Config)
        config_from_dict(dataclasses.asdict(cfg))  # what loaded also reloads


@settings(max_examples=300, deadline=None, database=None)
@given(doc=toml_documents(), overrides=st.lists(st.tuples(st.sampled_from(KEYS), VALUES).map("=".join), max_size=4))
def test_config_loader_fuzz(doc, overrides):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_text(doc)
        check_loader(lambda: load_config(path, overrides))


@settings(max_examples=100, deadline=None, database=None)
@given(payload=st.binary(max_size=200))
def test_config_loader_fuzz_bytes(payload):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_bytes(payload)
        check_loader(lambda: load_config(path))
