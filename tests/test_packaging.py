"""The sdist carries the license and the tests; the metadata names the extras."""

from __future__ import annotations

import subprocess
import sys
import tarfile
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_metadata_has_license_urls_classifiers_and_extras():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert "crowdplan developers" in (ROOT / "LICENSE").read_text()
    assert project["urls"] and any(c.startswith("Programming Language :: Python :: 3") for c in project["classifiers"])
    extras = project["optional-dependencies"]
    assert any(dep.startswith("moviepy") for dep in extras["video"])
    assert any(dep.startswith("tensorboard") for dep in extras["tensorboard"])


@pytest.mark.slow
def test_sdist_contains_tests_and_license(tmp_path):
    pytest.importorskip("build")
    out = subprocess.run(
        [sys.executable, "-m", "build", "--sdist", "--no-isolation", "-o", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if out.returncode != 0 and "Missing dependencies" in out.stdout + out.stderr:
        pytest.skip("this environment lacks the build backend")
    assert out.returncode == 0, out.stderr[-2000:]
    (sdist,) = tmp_path.glob("crowdplan-*.tar.gz")
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert {"LICENSE", "tests/test_packaging.py", "tests/sim/test_world.py", "CHANGELOG.md"} <= names
    assert not any("__pycache__" in n for n in names)
