"""The README stays short, and the docs point only at files that exist."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_readme_is_a_ten_minute_read():
    assert len((ROOT / "README.md").read_text()) < 10_000


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_relative_links_resolve(doc):
    for target in LINK.findall(doc.read_text()):
        if "://" not in target:
            assert (doc.parent / target).exists(), f"{doc.name} links to missing {target}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_no_pointers_outside_the_repository(doc):
    text = doc.read_text()
    assert "REFERENCE.md" not in text
    assert "not in the repository" not in text
    assert not re.search(r"\bissues? #?\d+\b", text, re.I), "issue numbers mean nothing to a reader of the repository"


def test_the_readme_policy_example_is_a_working_plugin():
    import numpy as np

    from crowdplan.config import load_config
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.policies import Policy

    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    (example,) = [b for b in blocks if "def make(cfg)" in b]
    assert len(example.strip().splitlines()) <= 20
    namespace: dict = {}
    exec(example, namespace)  # noqa: S102 (the README's own code)
    cfg = load_config(overrides=["sim.n_humans=0"])
    policy = namespace["make"](cfg)
    assert isinstance(policy, Policy)
    result = evaluate(cfg, policy, episodes=2)
    assert result.summary["success_rate"] == 1.0  # alone, straight to the goal
    assert np.isfinite(result.summary["nav_time_s"])
