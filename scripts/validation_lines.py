"""Lines of hand-written validation in a package (issue 15's measure), per file and in all.

Counts every ``if`` whose body raises (its test, message and raise) and every function whose
name says it checks, validates or upgrades (a checkpoint or a checksum is not a check). Compare trees formatted alike (``ruff format``)::

    python scripts/validation_lines.py sparsevis
"""

import ast
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "sparsevis")
NAME = re.compile(
    r"(^|_)(check(?!point|sum)|validate|valid|upgrade|checked|require|ensure|_real|_interval|_finite|_count|_number|_pair|_range)",
    re.I,
)
total = 0
per = {}
for f in sorted(root.rglob("*.py")):
    tree = ast.parse(f.read_text())
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and NAME.search(node.name):
            lines.update(range(node.lineno, node.end_lineno + 1))
        if isinstance(node, ast.If) and any(isinstance(s, ast.Raise) for s in node.body):
            lines.update(range(node.lineno, node.body[-1].end_lineno + 1))
    if lines:
        per[str(f.relative_to(root))] = len(lines)
        total += len(lines)
for k, v in sorted(per.items(), key=lambda kv: -kv[1])[:25]:
    print(f"{v:5d} {k}")
print("total", total)
