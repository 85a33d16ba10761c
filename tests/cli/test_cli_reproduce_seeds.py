"""``reproduce --seeds``: a generated sweep, continued by the same command, refused under other settings."""

import json
import sys
from pathlib import Path

import pytest

from crowdplan.cli.main import main
from crowdplan.distributed.sweep import SweepState


def _err_line(capsys):
    err = capsys.readouterr().err.strip()
    assert err.startswith("crowdplan: error:") and "\n" not in err
    return err


@pytest.fixture
def fake_sweep(monkeypatch):
    """The sweep's folder checks and state file without its tasks; records each call's (seeds, resume)."""
    calls = []

    def run_sweep(spec, root, resume=False, serial=False, **kw):
        SweepState(Path(root).resolve(), spec, resume).begin()
        calls.append((spec.seeds, resume, serial))

    monkeypatch.setattr("crowdplan.distributed.reproduce.run_sweep", run_sweep)
    monkeypatch.setattr("crowdplan.evaluation.seeds.aggregate", lambda files: {})
    return calls


def test_seeds_run_as_a_sweep_continued_by_the_same_command(tmp_path, capsys, fake_sweep):
    out = tmp_path / "s"
    args = ["reproduce", "--quick", "--seeds", "0,1", "--out", str(out), "--quiet", "--serial"]
    assert main(args) == 0
    text = (out / "sweep.toml").read_text()
    assert "seeds = [0, 1]" in text and "variant_folder = false" in text and "episodes = 10" in text
    assert '"a2cmp_noil"' in text and "[report]" in text  # every policy of the one-seed pipeline, and its report
    assert main(args) == 0  # the same command again continues the folder
    assert fake_sweep == [((0, 1), False, True), ((0, 1), True, True)]
    assert main([*args, "--episodes", "4"]) == 2
    assert "started with other seeds or settings" in _err_line(capsys)
    assert main([*args, "--humans", "3"]) == 2
    _err_line(capsys)
    assert main(["reproduce", "--resume", "--seeds", "0", "--out", str(out), "--serial"]) == 2
    assert "runs seeds 0,1, not 0" in _err_line(capsys)
    assert main(["reproduce", "--resume", "--out", str(out), "--serial", "--quiet"]) == 0
    assert fake_sweep[-1] == ((0, 1), True, True)
    assert (out / "sweep.toml").read_text() == text
    assert main([*args, "--episodes", "4", "--overwrite"]) == 0  # a folder it made may be replaced
    assert "episodes = 4" in (out / "sweep.toml").read_text() and fake_sweep[-1][1] is False
    assert json.loads((out / "seeds.json").read_text()) == {}


def test_seeds_need_ray_only_when_run_in_parallel(tmp_path, capsys, monkeypatch, fake_sweep):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails, as without the extra
    out = tmp_path / "s"
    assert main(["reproduce", "--quick", "--seeds", "0,1", "--out", str(out), "--quiet"]) == 2
    assert "crowdplan[ray]" in _err_line(capsys) and not out.exists()
    assert main(["reproduce", "--quick", "--seeds", "0,1", "--out", str(out), "--quiet", "--serial"]) == 0
    assert main(["reproduce", "--quick", "--seeds", "0", "--serial", "--cpus", "2", "--out", str(out)]) == 2
    assert "--serial" in _err_line(capsys)
    assert main(["reproduce", "--quick", "--cpus", "2", "--out", str(tmp_path / "one")]) == 2
    assert "--seeds" in _err_line(capsys)
