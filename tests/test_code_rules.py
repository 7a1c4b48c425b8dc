"""Size rules of the robot and control layers (issue 15): no compiled kernel takes more than 12 arguments, no
module is longer than 500 lines."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "stickslip"
LAYERS = ("robot", "control")
MODULES = sorted(p for layer in LAYERS for p in (SRC / layer).glob("*.py"))


def _compiled(tree: ast.Module) -> list[ast.FunctionDef]:
    return [
        node for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef) and any("njit" in ast.unparse(d) for d in node.decorator_list)
    ]  # fmt: skip


@pytest.mark.parametrize("path", MODULES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_compiled_kernel_takes_more_than_12_arguments(path):
    wide = {f.name: len(f.args.args) for f in _compiled(ast.parse(path.read_text())) if len(f.args.args) > 12}
    assert not wide, f"{path.name}: group the arguments of {wide} (records or tuples of arrays)"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_module_is_longer_than_500_lines(path):
    n = len(path.read_text().splitlines())
    assert n <= 500, f"{path.name} has {n} lines; split it by content"


def test_the_rules_see_the_kernels():
    """The scan finds the compiled closed loop and the step (a rule that checks nothing would pass)."""
    names = {f.name for p in MODULES for f in _compiled(ast.parse(p.read_text()))}
    assert {"closed_loop_kernel", "pid_learn", "id_observe", "step", "integrate"} <= names
