"""No function of the package runs over 80 lines (issue 30): a long function is split along
its steps (as rsl_rl's PPO splits ``act``, ``process_env_step``, ``compute_returns``,
``update``), docstring included in the count."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "sparsevis"
MAX_LINES = 80


def long_functions(source: str, max_lines: int = MAX_LINES) -> list[tuple[str, int]]:
    """(name, lines) of each function or method in ``source`` longer than ``max_lines``."""
    return [
        (node.name, node.end_lineno - node.lineno + 1)
        for node in ast.walk(ast.parse(source))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > max_lines
    ]


def test_the_check_finds_a_long_function():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    assert long_functions(f"def f():\n{body}\n") == [("f", MAX_LINES + 1)]
    assert long_functions(f"def f():\n{body}\n", max_lines=MAX_LINES + 1) == []


def test_no_function_of_the_package_is_over_80_lines():
    found = {
        f"{path.relative_to(PACKAGE.parent)}:{name}": n
        for path in sorted(PACKAGE.rglob("*.py"))
        for name, n in long_functions(path.read_text())
    }
    assert not found, f"functions over {MAX_LINES} lines (split them along their steps): {found}"
