"""The package's layers import only downward; an upward import fails here instead of in review.

Every import in src/crowdplan counts, including those inside functions (lazy imports still
couple the layers). Modules of one layer may import each other.
"""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

# Lowest first. A module belongs to the longest prefix that names it.
LAYERS = [
    ("crowdplan", "crowdplan.errors", "crowdplan.types", "crowdplan.processes"),
    ("crowdplan.config",),
    # Pure checkpoint I/O (safetensors + JSON, and config's size limits); the policies layer reads it.
    ("crowdplan.training.checkpoint",),
    ("crowdplan.sim",),
    ("crowdplan.scenarios",),
    ("crowdplan.envs",),
    ("crowdplan.policies",),
    ("crowdplan.rollout", "crowdplan.records", "crowdplan.parallel_rollout"),
    ("crowdplan.evaluation",),
    ("crowdplan.training",),
    ("crowdplan.visualization",),
    ("crowdplan.pipeline",),
    ("crowdplan.distributed",),  # sweeps and sharded evaluation run the trainers and the evaluation
    ("crowdplan.cli",),
]


def layer_of(module: str) -> int:
    matches = [
        (len(p), i) for i, names in enumerate(LAYERS) for p in names if module == p or module.startswith(p + ".")
    ]
    assert matches, f"{module} belongs to no layer; add it to LAYERS"
    return max(matches)[1]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(source: str, module: str, is_package: bool = False) -> list[tuple[str, int]]:
    """Every crowdplan module that ``source`` (module ``module``) imports, with its line; relative ones resolved."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join([*base, *([node.module] if node.module else [])])
            out += [(target if node.module else f"{target}.{a.name}", node.lineno) for a in node.names]
    return [(m, line) for m, line in out if m == "crowdplan" or m.startswith("crowdplan.")]


def upward_imports(source: str, module: str, is_package: bool = False) -> list[str]:
    return [
        f"{module}:{line} imports {target}"
        for target, line in imports(source, module, is_package)
        if layer_of(target) > layer_of(module)
    ]


def test_imports_flow_downward_only():
    upward = []
    for path in sorted((SRC / "crowdplan").rglob("*.py")):
        upward += upward_imports(path.read_text(), module_name(path), path.name == "__init__.py")
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_the_walk_catches_lazy_and_relative_upward_imports():
    lazy = "import numpy\n\ndef f():\n    from crowdplan.cli.train import run\n"
    assert upward_imports(lazy, "crowdplan.sim.world") == ["crowdplan.sim.world:4 imports crowdplan.cli.train"]
    relative = "from ..training import dvl\nfrom . import features\n"
    assert imports(relative, "crowdplan.policies.dvl") == [
        ("crowdplan.training", 1),
        ("crowdplan.policies.features", 2),
    ]
    assert upward_imports(relative, "crowdplan.policies.dvl") == ["crowdplan.policies.dvl:1 imports crowdplan.training"]
    assert upward_imports("from crowdplan.training.checkpoint import load_checkpoint\n", "crowdplan.policies.x") == []


def private_imports(source: str, module: str) -> list[str]:
    """``from crowdplan.x import _name`` in another module: a private name used across a module boundary."""
    return [
        f"{module}:{node.lineno} imports {node.module}.{a.name}"
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("crowdplan") and node.module != module
        for a in node.names
        if a.name.startswith("_") and not a.name.startswith("__")
    ]


def test_no_module_imports_another_modules_private_names():
    found = []
    for path in sorted((SRC / "crowdplan").rglob("*.py")):
        found += private_imports(path.read_text(), module_name(path))
    assert not found, "private names imported across modules (make them public):\n" + "\n".join(found)
    sample = "from crowdplan.visualization.animation import _Frames, pick_overlay\nfrom crowdplan import __version__\n"
    assert private_imports(sample, "crowdplan.visualization.video") == [
        "crowdplan.visualization.video:1 imports crowdplan.visualization.animation._Frames"
    ]
