"""The package's imports flow one way: no module imports itself through others (every
import counted, module-level, late and ``TYPE_CHECKING`` alike), and the layers point down
(entry points -> training / evaluation -> envs / transforms / curriculum -> schema)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "sparsevis"
#: Layers that may not import the ones named against them.
LOWER_LAYERS = {
    "sparsevis.schema": ("sparsevis.",),  # anything outside the schema
    "sparsevis.envs": ("sparsevis.training", "sparsevis.evaluation", "sparsevis.train", "sparsevis.evaluate"),
    "sparsevis.transforms": ("sparsevis.training", "sparsevis.evaluation", "sparsevis.envs", "sparsevis.train"),
    "sparsevis.curriculum": ("sparsevis.training", "sparsevis.evaluation", "sparsevis.train", "sparsevis.evaluate"),
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Every module of the package that ``name`` imports, anywhere in its file."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            for alias in node.names:
                target = f"{base}.{alias.name}"
                found.add(target if target in modules else base)
    return {m for m in found if m in modules and m != name}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_itself_through_others():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_one():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_lower_layers_never_import_upper_ones():
    wrong = []
    for name, deps in _graph().items():
        for layer, forbidden in LOWER_LAYERS.items():
            if name == layer or name.startswith(layer + "."):
                wrong += [
                    (name, d) for d in deps if d.startswith(forbidden) and not (d == layer or d.startswith(layer + "."))
                ]
    assert wrong == []
