"""Policies from outside crowdplan: ``--policy module:factory`` and ``--policy sb3:model.zip``.

A factory is called as ``factory(cfg)`` with the run's :class:`~crowdplan.config.Config`,
or ``factory(cfg, model)`` when ``--model`` is given, and returns any object with
the :class:`~crowdplan.policies.base.Policy` protocol: a ``name`` and
``act(obs, rng) -> PolicyOutput``. ``module`` is a dotted module on ``sys.path``
or a path to a ``.py`` file. See docs/plugins.md.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError
from crowdplan.policies.base import Policy

SB3_PREFIX = "sb3:"


def is_plugin(spec: str) -> bool:
    """Whether a ``--policy`` value names a plug-in rather than a built-in policy."""
    return ":" in spec


def load_plugin(spec: str, cfg: Config, model: str | Path | None = None, mode: str = "greedy") -> Policy:
    """The policy a ``module:factory`` or ``sb3:model.zip`` spec names, checked against the protocol."""
    if spec.startswith(SB3_PREFIX):
        if model is not None:
            raise CrowdplanError(f"--policy {spec!r} names its model file itself; drop --model")
        from crowdplan.policies.sb3 import load_sb3_policy

        return load_sb3_policy(spec.removeprefix(SB3_PREFIX), cfg, mode)
    module_name, _, attr = spec.rpartition(":")
    if not module_name or not attr.isidentifier():
        raise CrowdplanError(
            f"--policy {spec!r}: write a plug-in as module:factory or path/to/file.py:factory, e.g. my_policy.py:make"
        )
    factory = getattr(_import(module_name, spec), attr, None)
    if factory is None:
        raise CrowdplanError(f"--policy {spec!r}: {module_name} has no attribute {attr!r}; check the factory's name")
    if not callable(factory):
        raise CrowdplanError(f"--policy {spec!r}: {module_name}.{attr} is not callable; name a function or class")
    try:
        policy = factory(cfg) if model is None else factory(cfg, model)
    except CrowdplanError:
        raise
    except Exception as e:
        how = "factory(cfg, model)" if model is not None else "factory(cfg)"
        raise CrowdplanError(f"--policy {spec!r}: {how} failed: {type(e).__name__}: {_one_line(e)}") from e
    return check_policy(policy, spec)


def check_policy(policy: Any, spec: str) -> Policy:
    """``policy`` if it has the Policy protocol's members, else a one-line error naming the first one missing."""
    act = getattr(policy, "act", None)
    if not callable(act):
        raise CrowdplanError(
            f"--policy {spec!r} returned a {type(policy).__name__}, not a policy: it has no act(obs, rng) method"
        )
    name = getattr(policy, "name", None)
    if not isinstance(name, str) or not name:
        raise CrowdplanError(
            f"--policy {spec!r} returned a {type(policy).__name__} without a `name` string; give it one, e.g. "
            "name = 'mine'"
        )
    return policy


def _import(module_name: str, spec: str):
    """A module by dotted name, or from a ``.py`` file path (registered under its stem)."""
    if module_name.endswith(".py") or "/" in module_name or "\\" in module_name:
        path = Path(module_name).expanduser()
        if not path.is_file():
            raise CrowdplanError(f"--policy {spec!r}: no file {str(path)!r}; give the path to a .py file")
        name = f"crowdplan_plugin_{path.stem}"
        loader_spec = importlib.util.spec_from_file_location(name, path)
        if loader_spec is None or loader_spec.loader is None:
            raise CrowdplanError(f"--policy {spec!r}: {str(path)!r} is not a Python file; give a .py file")
        module = importlib.util.module_from_spec(loader_spec)
        sys.modules[name] = module  # dataclasses and pickling look the module up by name
        try:
            loader_spec.loader.exec_module(module)
        except Exception as e:
            sys.modules.pop(name, None)
            raise CrowdplanError(
                f"--policy {spec!r}: importing {path} failed: {type(e).__name__}: {_one_line(e)}"
            ) from e
        return module
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        if e.name and module_name.startswith(e.name):
            raise CrowdplanError(
                f"--policy {spec!r}: no module named {e.name!r}; put it on PYTHONPATH or give a path/to/file.py"
            ) from e
        raise CrowdplanError(f"--policy {spec!r}: importing {module_name} failed: {_one_line(e)}") from e
    except Exception as e:
        raise CrowdplanError(
            f"--policy {spec!r}: importing {module_name} failed: {type(e).__name__}: {_one_line(e)}"
        ) from e


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text[:200] + ("..." if len(text) > 200 else "")
