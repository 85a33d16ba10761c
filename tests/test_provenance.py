"""run.json says which code and which library versions produced a run."""

from __future__ import annotations

import json
import subprocess
from importlib import metadata

from crowdplan import provenance as prov
from crowdplan.config import load_config
from crowdplan.training.runs import prepare_run_dir


def test_provenance_names_versions_commit_and_host():
    info = prov.provenance()
    assert info["versions"]["numpy"] == metadata.version("numpy")
    assert info["versions"]["torch"] == metadata.version("torch")
    assert set(prov.TRACKED_PACKAGES) <= set(info["versions"])
    assert info["crowdplan_version"] == prov.crowdplan_version()
    assert info["host"] and info["python"]


def test_git_commit_outside_a_repository_is_none(tmp_path):
    assert prov.git_commit(tmp_path) is None


def test_git_commit_inside_a_repository(tmp_path):
    if subprocess.run(["git", "--version"], capture_output=True).returncode != 0:
        return
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    env_args = ["-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(["git", *env_args, "-C", str(tmp_path), "commit", "-q", "--allow-empty", "-m", "x"], check=True)
    head = subprocess.run(["git", "-C", str(tmp_path), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    assert prov.git_commit(tmp_path) == head.strip()


def test_missing_git_binary_does_not_fail(monkeypatch):
    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(prov.subprocess, "run", no_git)
    assert prov.git_commit() is None


def test_version_falls_back_to_the_source_tree(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(prov.metadata, "version", missing)
    from crowdplan import __version__

    assert prov.crowdplan_version() == __version__
    assert prov.package_version("numpy") is None


def test_run_json_records_provenance(tmp_path):
    cfg = load_config(overrides=["sim.n_humans=2"])
    run = prepare_run_dir(tmp_path / "run", cfg, "dvl", resume=False, overwrite=False)
    run.release()
    info = json.loads((run.path / "run.json").read_text())
    assert info["algo"] == "dvl"
    assert info["versions"]["numpy"] == metadata.version("numpy")
    assert {"crowdplan_version", "git_commit", "host", "python"} <= set(info)
