"""`--policy file.py:factory` on the command line: the shipped example evaluates and renders; errors are one line."""

import json
from pathlib import Path

from crowdplan.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "my_policy.py"


def test_example_plugin_evaluates_on_test_cases(capsys, monkeypatch):
    monkeypatch.chdir(EXAMPLE.parents[1])
    spec = "examples/my_policy.py:make"  # the form docs/plugins.md shows
    assert main(["evaluate", "--policy", spec, "--episodes", "3", "--batch", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == spec and summary["episodes"] == 3
    assert summary["success_rate"] + summary["collision_rate"] + summary["timeout_rate"] == 1.0
    assert summary["path_length_m"] > 0  # it moved: the plug-in's velocities drove the robot


def test_example_plugin_renders(tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert main(["render", "--policy", f"{EXAMPLE}:make", "--case", "1", "--humans", "2", "--out", str(out)]) == 0
    assert out.stat().st_size > 0


def test_plugin_errors_exit_2_in_one_line(tmp_path, capsys):
    for spec in (f"{EXAMPLE}:nope", f"{tmp_path}/absent.py:make", "absent_module_q:make", "sb3:absent.zip"):
        assert main(["evaluate", "--policy", spec, "--episodes", "1"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("crowdplan: error: ") and err.count("\n") == 1, err


def test_docs_show_the_example_verbatim():
    docs = (EXAMPLE.parents[1] / "docs" / "plugins.md").read_text()
    snippet = docs.split("```python\n", 1)[1].split("```", 1)[0]
    assert snippet.strip() in EXAMPLE.read_text()
    assert len(snippet.strip().splitlines()) <= 30
