"""A sweep's own training stages ([[train]], curricula) and evaluation settings ([[evaluate.settings]])."""

import json
from pathlib import Path

import pytest

from crowdplan.distributed.graph import build_graph
from crowdplan.distributed.spec import SweepSpecError, load_sweep
from crowdplan.distributed.sweep import run_sweep
from crowdplan.evaluation.aggregate import write_table_summaries
from crowdplan.training.checkpoint import load_checkpoint

ROOT = Path(__file__).resolve().parents[2]

# DVL -> A2CMP-attention taught by it -> the same among 3 humans, warm-started; each policy in two worlds.
CURRICULUM = """
config = "quick"
seeds = [0]
variant_folder = false
set = ["sim.n_humans=2", "dvl.il_epochs=10", "dvl.rl_episodes=4", "a2cmp.rl_episodes=4",
       "a2cmp.validation_every=2", "a2cmp.checkpoint_every=2", "a2cmp.validation_cases=2"]

[[train]]
name = "dvl"
algo = "dvl"

[[train]]
name = "att"
algo = "a2cmp"
teacher = "dvl"
set = ["a2cmp.encoder=\\"attention\\""]

[[train]]
name = "att3"
algo = "a2cmp"
init_from = "att"
set = ["sim.n_humans=3", "a2cmp.encoder=\\"attention\\""]

[evaluate]
policies = ["orca", "dvl", "att3", "att3_sampled"]
nearest = ["dvl"]
episodes = 3

[[evaluate.settings]]
name = "two"

[[evaluate.settings]]
name = "three"
set = ["sim.n_humans=3"]
"""


def _load(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return load_sweep(path)


def test_without_train_a_sweep_is_the_paper_pipeline(tmp_path):
    spec = _load(tmp_path, 'seeds = [0]\nablation = true\n[evaluate]\npolicies = ["a2cmp_sampled"]\n')
    assert spec.stages() == ["dvl", "a2cmp", "a2cmp_noil"] and spec.stage("a2cmp").teacher == "dvl"
    assert spec.evaluated("a2cmp_sampled").stage == "a2cmp" and spec.evaluated("a2cmp_sampled").mode == "sample"
    assert [s.folder for s in spec.settings] == ["eval"] and spec.nearest == ()
    train = next(n for n in build_graph(spec, tmp_path / "o") if n.id == "base/seed0/train_a2cmp")
    assert train.deps == ("base/seed0/train_dvl",) and train.payload["teacher"] == str(tmp_path / "o/base/seed0/dvl")


def test_each_seed_gets_one_report_after_its_evaluation(tmp_path):
    spec = _load(tmp_path, 'seeds = [0, 1]\n[evaluate]\npolicies = ["dvl"]\n[report]\nanimations = 1\n')
    reports = [n for n in build_graph(spec, tmp_path / "o") if n.kind == "report"]
    assert [(n.id, n.deps) for n in reports] == [(f"base/seed{k}/report", (f"base/seed{k}/merge",)) for k in (0, 1)]


def test_stages_chain_teachers_and_warm_starts_and_settings_get_their_own_folders(tmp_path):
    spec = _load(tmp_path, CURRICULUM)
    assert spec.stages() == ["dvl", "att", "att3"]
    assert spec.policies == ("orca", "dvl", "att3", "att3_sampled") and spec.nearest == ("dvl",)
    nodes = {n.id: n for n in build_graph(spec, tmp_path / "o")}
    run = tmp_path / "o" / "seed0"
    att3 = nodes["seed0/train_att3"]
    assert att3.deps == ("seed0/train_att",) and att3.payload["teacher"] is None
    assert (
        f'init_from = "{run / "att"}"' in att3.payload["config_toml"] and "n_humans = 3" in att3.payload["config_toml"]
    )
    assert nodes["seed0/train_att"].payload["teacher"] == str(run / "dvl")
    shard = nodes["seed0/three/eval_dvl_0-2"]
    assert shard.payload["nearest"] and shard.payload["model"] == str(run / "dvl")
    assert "n_humans = 3" in shard.payload["config_toml"] and shard.payload["out"].startswith(str(run / "eval-three"))
    assert not nodes["seed0/two/eval_att3_0-2"].payload["nearest"]
    assert nodes["seed0/two/eval_att3_sampled_0-2"].payload["mode"] == "sample"
    assert "n_humans = 2" in nodes["seed0/two/merge"].payload["config_toml"]
    assert nodes["aggregate"].deps == ("seed0/two/merge", "seed0/three/merge")


BASE = 'seeds = [0]\n[[train]]\nname = "dvl"\nalgo = "dvl"\n'


@pytest.mark.parametrize(
    "text, message",
    [
        ("seeds = [0]\ntrain = 3\n", "'train' must be a list of tables"),
        (BASE + '[[train]]\nname = "dvl"\nalgo = "dvl"\n', "train[1].name must be a unique name"),
        ('seeds = [0]\n[[train]]\nname = "a_sampled"\nalgo = "a2cmp"\n', "train[0].name must be a unique name"),
        ('seeds = [0]\n[[train]]\nname = "Eval"\nalgo = "dvl"\n', "train[0].name must be a unique name"),
        ('seeds = [0]\n[[train]]\nname = "eval"\nalgo = "dvl"\n', "train[0].name must be a unique name"),
        ('seeds = [0]\n[[train]]\nname = "x"\nalgo = "ppo"\n', "algo must be one of dvl, a2cmp"),
        ('seeds = [0]\n[[train]]\nname = "x"\nalgo = "dvl"\nteachr = "y"\n', "train[0].'teachr' (did you mean"),
        (BASE + '[[train]]\nname = "a"\nalgo = "a2cmp"\nteacher = "b"\n', "teacher = 'b' must name a dvl stage"),
        (BASE + '[[train]]\nname = "a"\nalgo = "a2cmp"\ninit_from = "dvl"\n', "must name a a2cmp stage"),
        (BASE + '[[train]]\nname = "b"\nalgo = "dvl"\nteacher = "dvl"\n', "teacher is for A2CMP stages"),
        (BASE + '[[train]]\nname = "a"\nalgo = "a2cmp"\n', "imitates a DVL: add teacher"),
        ("ablation = true\n" + BASE, "with [[train]], list it as a stage"),
        (
            BASE + '[evaluate]\npolicies = ["a2cmp"]\n',
            "cannot evaluate policy 'a2cmp'; choose from orca, straight, dvl",
        ),
        (BASE + '[evaluate]\npolicies = ["dvl_sampled"]\n', "cannot evaluate policy 'dvl_sampled'"),
        (BASE + '[evaluate]\nnearest = ["sarl"]\n', "'evaluate.nearest' must list evaluated policies"),
        ('seeds = [0]\n[evaluate]\nsettings = "x"\n', "'evaluate.settings' must be a list of tables"),
        ('seeds = [0]\n[[evaluate.settings]]\nname = "a b"\n', "evaluate.settings[0].name must be a unique name"),
        ('seeds = [0]\n[[evaluate.settings]]\nname = "a"\n[[evaluate.settings]]\nname = "a"\n', "unique name"),
        ('seeds = [0]\n[[evaluate.settings]]\nname = "a"\nset = "sim.n_humans=3"\n', "settings.a.set' must be a list"),
        ('seeds = [0]\n[report]\n[[evaluate.settings]]\nname = "a"\n', "a [report] is the paper pipeline's"),
        ("seeds = [0]\n[report]\n" + BASE.removeprefix("seeds = [0]\n"), "a [report] is the paper pipeline's"),
    ],
)
def test_bad_stages_and_settings_are_one_line_errors(tmp_path, text, message):
    with pytest.raises(SweepSpecError) as err:
        _load(tmp_path, text)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_settings_bad_override_is_found_before_any_training(tmp_path):
    from crowdplan.config import ConfigError

    with pytest.raises(ConfigError, match="n_humans"):
        _load(tmp_path, 'seeds = [0]\n[[evaluate.settings]]\nname = "a"\nset = ["sim.n_human=3"]\n')


@pytest.mark.slow
def test_a_curriculum_sweep_runs_and_writes_one_table_per_setting(tmp_path):
    spec = _load(tmp_path, CURRICULUM)
    out = tmp_path / "out"
    run_sweep(spec, out, serial=True)
    run = out / "seed0"
    warm = load_checkpoint(run / "att3" / "checkpoints" / "last.safetensors")[1]["il_summary"]
    assert warm["warm_start"] == str(run / "att") and warm["source_humans"] == 2  # RL began from the stage before
    for setting in ("two", "three"):
        summary = json.loads((run / f"eval-{setting}" / "summary.json").read_text())
        assert sorted(summary) == ["att3", "att3_sampled", "dvl", "orca"]
        assert all(s["episodes"] == 3 for s in summary.values())
        head = (run / f"eval-{setting}" / "episodes_orca.csv").read_text().splitlines()
        assert len(head) == 4
    results = json.loads((out / "results.json").read_text())["results"]
    assert sorted(results) == ["three", "two"] and sorted(results["three"]) == ["att3", "att3_sampled", "dvl", "orca"]
    written = write_table_summaries([out], tmp_path / "tables", "crowdplan sweep s.toml")
    assert sorted(str(p.relative_to(tmp_path / "tables")) for p in written) == sorted(
        f"{s}/{p}-s0.json" for s in ("two", "three") for p in ("orca", "dvl", "att3", "att3_sampled")
    )
    # the 3-human world differs from the 2-human one for the same cases
    two = json.loads((run / "eval-two" / "summary.json").read_text())["orca"]
    three = json.loads((run / "eval-three" / "summary.json").read_text())["orca"]
    assert two != three


def test_the_leaderboard_names_exactly_files_its_sweep_writes():
    spec = load_sweep(ROOT / "examples" / "sweeps" / "leaderboard.toml")
    tables = json.loads((ROOT / "docs" / "data" / "tables.json").read_text())
    board = next(t for t in tables["tables"] if t["id"] == "leaderboard")
    assert spec.summaries is not None and board["sweep"]["file"] == "examples/sweeps/leaderboard.toml"
    folder = spec.summaries.relative_to((ROOT / "docs" / "data").resolve())
    written = {str(folder / s.name / f"{p}-s{k}") for s in spec.settings for p in spec.policies for k in spec.seeds}
    named = [r for row in board["rows"] for refs in row["sweep_cells"].values() for r in refs]
    assert len(named) == len(set(named)) and set(named) <= written
    assert {len(row["sweep_cells"]) for row in board["rows"]} == {len(board["columns"])} == {len(spec.settings)}
    assert spec.stage("dense20").init_from == "dense10" and spec.stage("dense10").init_from == "a2cmp_attention"
    assert set(spec.nearest) == {"dvl", "a2cmp"} and spec.episodes == 500


def test_the_documented_stages_example_is_a_valid_sweep_file(tmp_path):
    doc = (ROOT / "docs" / "distributed.md").read_text()
    block = doc[doc.index("## Training stages and evaluation settings") :].split("```toml\n", 1)[1].split("```", 1)[0]
    spec = _load(tmp_path, block)
    assert spec.stages() == ["dvl", "att", "att10"] and spec.stage("att10").init_from == "att"
    assert [s.folder for s in spec.settings] == ["eval-5", "eval-10"]


def test_the_paper_sweep_trains_each_reading_under_the_paper_preset():
    spec = load_sweep(ROOT / "examples" / "sweeps" / "paper.toml")
    assert spec.config.name == "paper.toml" and spec.seeds == (0, 1, 2) and spec.episodes == 500
    assert spec.stages() == ["dvl", "a2cmp", "noil", "noil_lr1e4", "noil_sgd"]
    assert spec.stage("a2cmp").teacher == "dvl"
    for name in ("noil", "noil_lr1e4", "noil_sgd"):
        assert "a2cmp.imitation=false" in spec.stage(name).overrides
    assert "a2cmp.lr=0.0001" in spec.stage("noil_lr1e4").overrides
    assert 'a2cmp.rl_optimizer="sgd"' in spec.stage("noil_sgd").overrides
    assert spec.summaries is not None and spec.summaries.name == "paper"
