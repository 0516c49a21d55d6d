"""A kernel takes a component's columns in the component's declared order (SystemContext.
columns) and names them: as parameters (`*ctx.columns(FootLock)`) or by unpacking a tuple
(`frame, mode, ... = pose_state`), in a call or bound first by `partial(kernel, ...)`.
Two same-typed arrays in the wrong order would animate wrongly without an error, so this
reads every system module and checks that each name a column lands on is that column's
field name (or ends with `_` + it; `_` skips one)."""

import ast
import importlib

import pytest

from engine.ecs import Component
from engine.motion.foot_ik import FootTables
from engine.motion.motion_tables import MotionTables
from tests.support import ROOT

SYSTEMS = sorted((ROOT / "systems").glob("*.py"))


def _names_fit(names: list[str], fields: list[str]) -> bool:
    return len(names) == len(fields) and all(n == "_" or n == f or n.endswith("_" + f) for n, f in zip(names, fields))


def check_module(source: str, components: dict[str, type]) -> list[str]:
    """Every mismatch between the columns a system passes and the names its kernel gives them."""
    tree = ast.parse(source)
    kernels = {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef)}
    problems = []
    for fn in kernels.values():
        for call in (n for n in ast.walk(fn) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)):
            args = call.args
            if call.func.id == "partial" and args and isinstance(args[0], ast.Name):   # its arguments bound first
                call_name, args = args[0].id, args[1:]
            else:
                call_name = call.func.id
            kernel = kernels.get(call_name)
            if kernel is None:
                continue
            params = [a.arg for a in kernel.args.args]
            at = 0
            for arg in args:
                starred = isinstance(arg, ast.Starred)
                inner = arg.value if starred else arg
                fields = _columns_of(inner, components)
                if fields is None:
                    at += 1
                    continue
                if starred:  # the columns land on consecutive parameters
                    names = params[at:at + len(fields)]
                    at += len(fields)
                else:  # a tuple the kernel unpacks
                    names = _unpacked(kernel, params[at])
                    at += 1
                if not _names_fit(names, fields):
                    problems.append(f"{kernel.name}: {names} do not follow {fields}")
    return problems


def _columns_of(node: ast.AST, components: dict[str, type]) -> list[str] | None:
    """The field names a call argument carries: ctx.columns(C), or a prebuilt table tuple
    (MotionTables.kernel_tables, FootTables.feet_tables)."""
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "columns"
            and len(node.args) == 1 and isinstance(node.args[0], ast.Name)):
        return [f.name for f in components[node.args[0].id].fields]
    if isinstance(node, ast.Attribute) and node.attr == "kernel_tables":
        return list(MotionTables.KERNEL_TABLES)
    if isinstance(node, ast.Attribute) and node.attr == "feet_tables":
        return list(FootTables.KERNEL_TABLES)
    return None


def _unpacked(kernel: ast.FunctionDef, param: str) -> list[str]:
    for node in ast.walk(kernel):
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Name) and node.value.id == param
                and isinstance(node.targets[0], ast.Tuple)):
            return [e.id for e in node.targets[0].elts if isinstance(e, ast.Name)]
    return [f"<{param} is never unpacked>"]


def components_of(module) -> dict[str, type]:
    return {k: v for k, v in vars(module).items() if isinstance(v, type) and issubclass(v, Component)}


@pytest.mark.parametrize("path", SYSTEMS, ids=lambda p: p.name)
def test_kernels_name_the_columns_they_are_given_in_order(path):
    module = importlib.import_module(f"systems.{path.stem}")
    assert check_module(path.read_text(), components_of(module)) == []


def test_the_systems_pass_columns_by_component():
    """The check is not vacuous: the motion and foot-lock systems hand columns over whole."""
    passed = sum("ctx.columns(" in p.read_text() for p in SYSTEMS)
    assert passed >= 2


GOOD = '''
def kernel(rows, lock, target, weight, locked):
    a, flag = lock
def foot_lock(ctx):
    kernel(rows, ctx.columns(Pair), *ctx.columns(FootLock))
'''


@pytest.mark.parametrize("source, complaint", [
    (GOOD, None),
    (GOOD.replace("a, flag = lock", "flag, a = lock"), "['flag', 'a'] do not follow ['a', 'flag']"),
    (GOOD.replace("target, weight, locked", "target, locked, weight"),
     "['target', 'locked', 'weight'] do not follow ['target', 'weight', 'locked']"),
    (GOOD.replace("    a, flag = lock\n", "    pass\n"), "<lock is never unpacked>"),
    (GOOD.replace("kernel(rows, ctx.columns(Pair), *ctx.columns(FootLock))",
                  "run = partial(kernel, rows, ctx.columns(Pair), *ctx.columns(FootLock))"), None),
    (GOOD.replace("target, weight, locked", "target, locked, weight").replace(
        "kernel(rows, ctx.columns(Pair), *ctx.columns(FootLock))",
        "ctx.cached('k', lambda: partial(kernel, rows, ctx.columns(Pair), *ctx.columns(FootLock)))()"),
     "['target', 'locked', 'weight'] do not follow ['target', 'weight', 'locked']"),
])
def test_a_swapped_pair_of_columns_is_found(source, complaint):
    from components.players import FootLock
    from tests.support.declarations import Pair

    problems = check_module(source, {"FootLock": FootLock, "Pair": Pair})
    if complaint is None:
        assert problems == []
    else:
        assert len(problems) == 1 and complaint in problems[0]
