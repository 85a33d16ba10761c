"""The sweep file: every key checked before work starts, with one-line errors; variants and stages."""

import pytest

from crowdplan.config import ConfigError
from crowdplan.distributed.spec import SweepSpecError, load_sweep


def _load(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return load_sweep(path)


def test_defaults_grid_variants_and_stages(tmp_path):
    spec = _load(tmp_path, 'seeds = [3, 4]\n[grid]\n"sim.n_humans" = [2, 3]\n"sim.scenario" = ["square_crossing"]\n')
    assert spec.config is None and spec.seeds == (3, 4) and spec.retries == 3
    assert spec.policies == ("orca", "dvl", "a2cmp") and spec.episodes == 500 and spec.phase == "test"
    assert [v.name for v in spec.variants()] == [
        "sim.n_humans=2,sim.scenario=square_crossing",
        "sim.n_humans=3,sim.scenario=square_crossing",
    ]
    v = spec.variants()[1]
    cfg = spec.run_config(v, 4, "a2cmp_noil")
    assert (cfg.sim.n_humans, cfg.sim.scenario, cfg.seed, cfg.a2cmp.imitation) == (3, "square_crossing", 4, False)
    assert spec.stages() == ["dvl", "a2cmp"]
    assert _load(tmp_path, "seeds = [0]\n").variants()[0].name == "base"


def test_stages_follow_the_evaluated_policies(tmp_path):
    assert _load(tmp_path, 'seeds = [0]\n[evaluate]\npolicies = ["orca"]\n').stages() == []
    assert _load(tmp_path, 'seeds = [0]\n[evaluate]\npolicies = ["dvl"]\n').stages() == ["dvl"]
    spec = _load(tmp_path, 'seeds = [0]\nablation = true\n[evaluate]\npolicies = ["a2cmp_sampled"]\n')
    assert spec.stages() == ["dvl", "a2cmp", "a2cmp_noil"] and spec.policies == ("a2cmp_sampled", "a2cmp_noil")


def test_config_is_a_preset_or_a_path_next_to_the_sweep_file(tmp_path):
    assert _load(tmp_path, 'config = "quick"\nseeds = [0]\n').config.name == "quick.toml"
    (tmp_path / "base.toml").write_text("[sim]\nn_humans = 3\n")
    spec = _load(tmp_path, 'config = "base.toml"\nseeds = [0]\n')
    assert spec.run_config(spec.variants()[0], 0).sim.n_humans == 3
    with pytest.raises(SweepSpecError, match="neither a file"):
        _load(tmp_path, 'config = "nope.toml"\nseeds = [0]\n')


@pytest.mark.parametrize(
    "text, message",
    [
        ("seed = [0]\n", "unknown sweep key 'seed' (did you mean 'seeds'?)"),
        ("seeds = [0]\n[evaluate]\nepisode = 3\n", "unknown sweep key evaluate.'episode' (did you mean 'episodes'?)"),
        ("ablation = true\n", "names no seeds"),
        ("seeds = []\n", "non-empty list of integers"),
        ("seeds = [1, 1]\n", "lists a value twice"),
        ("seeds = [-1]\n", "integers >= 0"),
        ("seeds = [0]\nretries = -1\n", "'retries' must be an integer >= 0"),
        ("seeds = [0]\n[evaluate]\nepisodes = 0\n", "'evaluate.episodes' must be an integer >= 1"),
        ("seeds = [0]\n[evaluate]\nshards = 1.5\n", "'evaluate.shards' must be an integer"),
        ('seeds = [0]\n[evaluate]\nphase = "train"\n', "'test' or 'val'"),
        ('seeds = [0]\n[evaluate]\npolicies = ["rrt"]\n', "cannot evaluate policy 'rrt'"),
        ('seeds = [0]\n[evaluate]\npolicies = ["a2cmp_noil"]\n', "needs ablation = true"),
        ("seeds = [0]\nablation = 1\n", "'ablation' must be true or false"),
        ('seeds = [0]\nset = "sim.n_humans=3"\n', "'set' must be a list"),
        ('seeds = [0]\n[grid]\n"sim.n_humans" = 3\n', "'grid' must be a table of non-empty lists"),
        ("seeds = [0\n", "not valid TOML"),
        ("seeds = [0]\nvariant_folder = 0\n", "'variant_folder' must be true or false"),
        ('seeds = [0]\nvariant_folder = false\n[grid]\n"sim.n_humans" = [2, 3]\n', "needs it"),
        ("seeds = [0]\nsummaries = 3\n", "'summaries' must be a folder path"),
        ("seeds = [0]\nreport = true\n", "'report' must be a table"),
        ("seeds = [0]\n[report]\nanimation = 1\n", "unknown sweep key report.'animation' (did you mean 'animations'?)"),
        ("seeds = [0]\n[report]\nmax_frames = 1\n", "'report.max_frames' must be an integer >= 2"),
    ],
)
def test_bad_sweep_files_are_one_line_errors(tmp_path, text, message):
    with pytest.raises(SweepSpecError) as err:
        _load(tmp_path, text)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_summaries_report_and_folders(tmp_path):
    spec = _load(tmp_path, 'seeds = [0]\nsummaries = "data/t3"\nvariant_folder = false\n[report]\nanimations = 0\n')
    assert spec.summaries == (tmp_path / "data" / "t3").resolve() and spec.report == (0, 80)
    assert spec.variant_dir(spec.variants()[0]) == "." and spec.source == str(tmp_path / "s.toml")
    plain = _load(tmp_path, "seeds = [0]\n")
    assert plain.summaries is None and plain.report is None and plain.variant_dir(plain.variants()[0]) == "base"


def test_every_runs_config_is_checked_up_front(tmp_path):
    with pytest.raises(ConfigError, match="did you mean 'n_humans'"):
        _load(tmp_path, 'seeds = [0]\n[grid]\n"sim.n_human" = [2]\n')
    with pytest.raises(ConfigError):
        _load(tmp_path, 'seeds = [0]\nset = ["dvl.rl_episodes=-5"]\n')
    with pytest.raises(SweepSpecError, match="does not exist"):
        load_sweep(tmp_path / "missing.toml")


def test_the_documented_example_is_a_valid_sweep_file(tmp_path):
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "distributed.md").read_text()
    block = doc[doc.index("## The sweep file") :].split("```toml\n", 1)[1].split("```", 1)[0]
    spec = _load(tmp_path, block)
    assert spec.summaries is not None and spec.summaries.name == "NAME" and spec.variant_folder
    assert spec.report == (2, 80) and spec.shards == 1 and len(spec.variants()) == 2
