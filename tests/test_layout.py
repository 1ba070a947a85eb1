"""The package's layout rules (issue 14), checked on the source itself.

- no module over 600 lines, no function over 100 lines of code (its
  docstring not counted; a compiled kernel whose unrolled maths cannot be
  cut says so with a ``# layout: unrolled kernel`` comment on its ``def``
  line or the line above);
- layers import one way: special functions ← parameters ← steady state ←
  relaxation / time-dependent model ← fitting ← sweeps ← plotting, CLI;
- only ``plotting`` imports matplotlib, only the CLI prints or exits, and no
  module but ``__main__`` imports the console-script module ``_softbond_cli``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src"
PACKAGE = SRC / "softbond"
FILES = sorted(PACKAGE.rglob("*.py"))
MARK = "# layout: unrolled kernel"

#: Layer of each top-level part of the package: a module may import only from
#: its own layer or lower ones (the explorer and the CLI sit on top).
LAYERS = {
    "errors": 0, "_checks": 0, "_numba": 0, "_io": 0, "_results": 0, "_progress": 0,
    "_pint": 0, "_toml": 0, "_budget": 1,
    "special": 1, "params": 2, "units": 3, "molecular": 3, "physical": 3, "consistency": 3,
    "experiments": 3, "config": 4, "data": 4, "files": 4, "_tables": 4,
    "steady": 5, "validity": 6, "relaxation": 6, "dynamics": 6,
    "linear_stability": 6,
    "protocol": 7, "convergence": 7, "paper": 8, "fitting": 8, "rsf": 8.5,
    "sweep": 9,
    "plotting": 10, "explore": 11, "cli": 11, "__init__": 12, "__main__": 12,
}


def _rel(path: Path) -> str:
    return path.relative_to(SRC).as_posix()


def _code_lines(node: ast.AST) -> int:
    body = node.body
    doc = 0
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        doc = body[0].end_lineno - body[0].lineno + 1
    return node.end_lineno - node.lineno + 1 - doc


def _marked(lines: list[str], node: ast.AST) -> bool:
    first = min([node.lineno] + [d.lineno for d in node.decorator_list])
    around = lines[max(first - 2, 0):node.lineno]
    return any(MARK in line for line in around)


def _top(path: Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return parts[0]


@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_module_and_function_sizes(path):
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    assert len(lines) <= 600, f"{_rel(path)}: {len(lines)} lines (at most 600)"
    too_long = [f"{node.name}() {_code_lines(node)} lines"
                for node in ast.walk(ast.parse(text))
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                and _code_lines(node) > 100 and not _marked(lines, node)]
    assert not too_long, f"{_rel(path)}: {', '.join(too_long)} (at most 100 lines of code)"


def _imports(path: Path) -> list[tuple[str, int]]:
    """(top-level softbond part, line) of every package-internal import."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel_parts = path.relative_to(PACKAGE).with_suffix("").parts
    pkg = list(rel_parts[:-1])  # the package "." means, for a module and an __init__ alike
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = [*base, *(node.module.split(".") if node.module else [])]
                if not target:  # "from . import x" at the package root
                    target = [node.names[0].name]
                found.append((target[0], node.lineno))
            elif node.module and node.module.split(".")[0] == "softbond":
                mod = node.module.split(".")
                found.append((mod[1] if len(mod) > 1 else node.names[0].name, node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                mod = a.name.split(".")
                if mod[0] == "softbond" and len(mod) > 1:
                    found.append((mod[1], node.lineno))
    return found


@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_layers_import_one_way(path):
    own = _top(path)
    if own not in LAYERS:
        pytest.fail(f"{_rel(path)}: its part {own!r} has no layer in tests/test_layout.py")
    upward = [f"line {line}: {target} (layer {LAYERS[target]})"
              for target, line in _imports(path)
              if target in LAYERS and target != own and LAYERS[target] > LAYERS[own]]
    assert not upward, (f"{_rel(path)} (layer {LAYERS[own]}) imports from above: "
                        + "; ".join(upward))


@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_only_plotting_imports_matplotlib_and_only_the_cli_prints(path):
    own = _top(path)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) \
                else [node.module or ""]
            if own not in ("plotting", "explore"):
                assert not any(n.split(".")[0] == "matplotlib" for n in names), \
                    f"{_rel(path)}:{node.lineno} imports matplotlib (only plotting may)"
            if path.name != "__main__.py":  # python -m softbond: the console script's path
                assert not any(n.split(".")[0] == "_softbond_cli" for n in names), \
                    f"{_rel(path)}:{node.lineno} imports the console-script module"
        if own not in ("cli", "explore") and isinstance(node, ast.Call) \
                and isinstance(node.func, ast.Name) and node.func.id in ("print", "exit"):
            pytest.fail(f"{_rel(path)}:{node.lineno} calls {node.func.id}() (only the CLI may)")
        if own not in ("cli", "explore") and isinstance(node, ast.Call) \
                and isinstance(node.func, ast.Attribute) and node.func.attr == "exit" \
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "sys":
            pytest.fail(f"{_rel(path)}:{node.lineno} calls sys.exit() (only the CLI may)")


def _readme_map() -> str:
    """The tree in the README's "Where things are" section."""
    text = (SRC.parent / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Where things are\n", 1)[1].split("\n## ", 1)[0]
    return section.split("```text\n", 1)[1].split("```", 1)[0]


def test_readme_map_matches_the_tree():
    named = set(re.findall(r"(?<![\w/.])([A-Za-z_]\w*(?:\.py\b|/))", _readme_map()))
    # every top-level module and subpackage has a line in the map ...
    top = {p.name + "/" if p.is_dir() else p.name for p in PACKAGE.iterdir()
           if p.suffix == ".py" or (p / "__init__.py").exists()}
    unmapped = sorted(top - named - {"__init__.py", "__main__.py"})
    assert not unmapped, f"README 'Where things are' does not say where these are: {unmapped}"
    # ... and every file or folder the map names exists in the package
    tree = {p.name + "/" if p.is_dir() else p.name for p in PACKAGE.rglob("*")
            if "__pycache__" not in p.parts}
    stale = sorted(named - tree - {"src/", "softbond/"})
    assert not stale, f"README 'Where things are' names what is not in the tree: {stale}"
