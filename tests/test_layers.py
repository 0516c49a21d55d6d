"""The layout is the architecture: from a file's path a reader knows what it may import.
This walks every import (AST, including imports inside functions) and fails on one that
reaches a layer above its own."""

import ast
from pathlib import Path

import pytest

from tests.support import ROOT

OURS = ("engine", "components", "systems", "game")

# (package prefix, what its modules may import of ours); the longest matching prefix rules.
ALLOWED = {
    "engine.ecs": ("engine.ecs",),
    "engine.linalg": ("engine.ecs",),
    "engine.motion": ("engine.ecs", "engine.linalg", "engine.motion"),
    "engine.ball": ("engine.ecs", "engine.linalg", "engine.ball", "engine.motion.placement"),
    "engine.sensors": ("engine.ecs", "engine.linalg", "engine.sensors"),
    "engine.render": ("engine.linalg", "engine.render"),
    "engine.net": ("engine.ecs", "engine.net"),
    "engine": (),
    "components": ("engine.ecs", "components"),
    "systems": ("engine", "components"),
    "game": OURS,
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, absolute module) of every import of ours in a module's source."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = node.module or ""
            if node.level:
                target = ".".join(package[: len(package) - (node.level - 1)] + ([node.module] if node.module else []))
            # `from engine.motion import motion_db` may import the module engine.motion.motion_db
            found += [(node.lineno, f"{target}.{alias.name}") for alias in node.names]
    return [(line, name) for line, name in found if name.split(".")[0] in OURS]


def rule_for(module: str) -> tuple[str, tuple[str, ...]]:
    prefix = max((p for p in ALLOWED if module == p or module.startswith(p + ".")), key=len)
    return prefix, ALLOWED[prefix]


def within(name: str, allowed: tuple[str, ...]) -> bool:
    return any(name == a or name.startswith(a + ".") for a in allowed)


def violations(source: str, module: str, is_package: bool = False) -> list[str]:
    layer, allowed = rule_for(module)
    return [f"{module}:{line}: {layer} imports {name}" for line, name in imports_of(source, module, is_package)
            # the imported name, or the module it is taken from, must be allowed
            if not (within(name, allowed) or within(name.rsplit(".", 1)[0], allowed))]


def test_no_layer_imports_upward():
    found = []
    for path in sorted(p for top in OURS for p in (ROOT / top).rglob("*.py")):
        found += violations(path.read_text(), module_name(path), path.name == "__init__.py")
    assert found == []


def test_every_engine_package_says_what_it_may_import():
    for init in sorted((ROOT / "engine").glob("*/__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert "import" in doc.lower(), f"{init.relative_to(ROOT)} does not say what it may import"


@pytest.mark.parametrize("source, module", [
    ("from components.ball import Ball\n", "engine.ecs.bad"),
    ("import game.cli\n", "engine.motion.bad"),
    ("def f():\n    from systems.rally import rally\n", "engine.ball.bad"),
    ("from engine.motion.bvh import read_bvh\n", "components.bad"),
    ("from engine.motion import motion_db\n", "engine.sensors.bad"),
    ("from ..motion import bvh\n", "engine.render.bad"),
    ("from engine.ball.trajectory import solve\n", "engine.motion.bad"),
    ("from game.config import load_sport\n", "systems.bad"),
])
def test_the_walk_catches_an_upward_import(source, module):
    assert len(violations(source, module)) == 1


@pytest.mark.parametrize("source, module", [
    ("from engine.ecs import World\n", "components.ok"),
    ("from engine.motion.placement import HitWindow\n", "engine.ball.ok"),
    ("from engine.linalg import matmul3\n", "engine.sensors.ok"),
    ("from . import schema\n", "engine.ecs.ok"),
    ("from components.ball import Ball\nfrom engine.ball import ballistics\n", "systems.ok"),
])
def test_the_walk_accepts_what_the_layers_allow(source, module):
    assert violations(source, module) == []


def test_kernels_are_compiled_in_one_place_and_never_with_fastmath():
    """Every numba kernel goes through engine.ecs.jit (cache on, fastmath off): a kernel
    that rounds differently per machine would break the state hash across machines."""
    compiled_elsewhere = []
    for path in sorted(p for top in OURS for p in (ROOT / top).rglob("*.py")):
        text = path.read_text()
        if path != ROOT / "engine" / "ecs" / "jit.py" and ("numba.njit" in text or "@njit" in text or "@jit" in text):
            compiled_elsewhere.append(str(path.relative_to(ROOT)))
        assert "fastmath" not in text.replace("never fastmath", ""), path
    assert compiled_elsewhere == []
