"""Plug-in policies by ``module:factory``: loaded from a file or sys.path, checked, and one-line errors otherwise."""

import sys

import pytest

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError
from crowdplan.policies.plugins import check_policy, is_plugin, load_plugin
from crowdplan.policies.registry import make_policy

GOOD = """
import numpy as np
from crowdplan.policies import PolicyOutput

class Stop:
    name = "stop"
    def __init__(self, cfg, model=None):
        self.cfg, self.model = cfg, model
    def act(self, obs, rng):
        return PolicyOutput(np.zeros((obs.batch_size, 2)), np.full(obs.batch_size, -1))

def make(cfg, model=None):
    return Stop(cfg, model)

not_callable = 3

def nameless(cfg):
    class P:
        def act(self, obs, rng): ...
    return P()

def no_act(cfg):
    class P:
        name = "x"
    return P()

def broken(cfg):
    raise ValueError("bad\\nsetting")
"""


@pytest.fixture
def plugin_file(tmp_path):
    path = tmp_path / "my_plugin.py"
    path.write_text(GOOD)
    return path


def _error(spec, model=None) -> str:
    with pytest.raises(CrowdplanError) as e:
        make_policy(spec, Config(), model)
    message = str(e.value)
    assert "\n" not in message
    return message


def test_file_plugin_gets_the_config_and_the_model(plugin_file):
    cfg = Config()
    policy = make_policy(f"{plugin_file}:make", cfg)
    assert policy.name == "stop" and policy.cfg is cfg and policy.model is None
    assert make_policy(f"{plugin_file}:make", cfg, "weights.bin").model == "weights.bin"


def test_dotted_module_on_sys_path(plugin_file, monkeypatch):
    monkeypatch.syspath_prepend(str(plugin_file.parent))
    monkeypatch.delitem(sys.modules, "my_plugin", raising=False)
    policy = make_policy("my_plugin:make", Config())
    assert type(policy).__module__ == "my_plugin"


def test_a_plugin_runs_through_the_episode_loop(plugin_file):
    from crowdplan.evaluation.runner import evaluate

    cfg = Config()
    result = evaluate(cfg, make_policy(f"{plugin_file}:make", cfg), 2, "test", progress=False)
    assert result.summary["timeout_rate"] == 1.0  # a robot that never moves never arrives


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("{file}:nothing", "has no attribute 'nothing'"),
        ("{file}:not_callable", "is not callable"),
        ("{file}:nameless", "without a `name` string"),
        ("{file}:no_act", "has no act(obs, rng) method"),
        ("{file}:broken", "factory(cfg) failed: ValueError: bad setting"),
        ("{dir}/missing.py:make", "no file"),
        ("no_such_module_xyz:make", "no module named 'no_such_module_xyz'"),
        ("{file}:", "write a plug-in as module:factory"),
        (":make", "write a plug-in as module:factory"),
    ],
)
def test_bad_plugins_are_one_line_errors(plugin_file, spec, expected):
    assert expected in _error(spec.format(file=plugin_file, dir=plugin_file.parent))


def test_a_file_that_fails_to_import_is_one_line(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy\nraise RuntimeError('no GPU here')\n")
    assert "importing" in _error(f"{bad}:make") and "RuntimeError: no GPU here" in _error(f"{bad}:make")
    syntax = tmp_path / "syntax.py"
    syntax.write_text("def make(:\n")
    assert "SyntaxError" in _error(f"{syntax}:make")


def test_names_without_a_colon_stay_built_in():
    assert not is_plugin("orca") and is_plugin("pkg.mod:make") and is_plugin("sb3:model.zip")
    assert make_policy("straight", Config()).name == "straight"


def test_check_policy_accepts_any_object_with_the_protocol():
    class Mine:
        name = "mine"

        def act(self, obs, rng):
            return None

    policy = Mine()
    assert check_policy(policy, "x:y") is policy
    with pytest.raises(CrowdplanError, match="returned a int, not a policy"):
        check_policy(3, "x:y")


def test_sb3_spec_rejects_model_flag():
    with pytest.raises(CrowdplanError, match="drop --model"):
        load_plugin("sb3:model.zip", Config(), model="other.zip")


def test_a_missing_dependency_is_told_apart_from_a_missing_module(tmp_path, monkeypatch):
    (tmp_path / "needs_dep.py").write_text("import not_installed_dep_q\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    message = _error("needs_dep:make")
    assert "importing needs_dep failed" in message and "not_installed_dep_q" in message
