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
from collections.abc import Sequence
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src"
PACKAGE = SRC / "softbond"
FILES = sorted(PACKAGE.rglob("*.py"))
MARK = "# layout: unrolled kernel"

#: Layer of each part of the package: a module may import only from its own
#: layer or lower ones (the explorer and the CLI sit on top). A part is a
#: top-level module or subpackage, except in ``inputs/``, whose modules sit at
#: layers of their own (the bond parameters under the steady law, the
#: protocol files above the time-dependent model); every part listed exists.
LAYERS = {
    "errors": 0, "_checks": 0, "_numba": 0, "_io": 0, "_results": 0, "_progress": 0,
    "example_data": 0,
    "inputs": 0, "inputs._pint": 0, "inputs._toml": 0, "_budget": 1, "special": 1,
    "inputs.catalog": 1,
    "inputs.params": 2, "inputs.molecular": 3, "inputs.scales": 3, "inputs.consistency": 3,
    "inputs.physical": 3, "inputs.experiments": 3,
    "inputs._tables": 4, "inputs.config": 4, "inputs.data": 4,
    "steady": 5, "relaxation": 6, "dynamics": 6, "linear_stability": 6,
    "inputs.protocol": 7, "convergence": 7, "paper": 8, "fitting": 8, "rsf": 8.5,
    "sweep": 9,
    "plotting": 10, "explore": 11, "cli": 11, "__init__": 12, "__main__": 12,
}
#: subpackages whose modules are parts of their own (see LAYERS)
SPLIT = ("inputs",)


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


def _module(path: Path) -> tuple[str, ...]:
    """The dotted module name of *path* inside the package (a package: its folder)."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return parts[:-1] if parts[-1] == "__init__" else parts


def _part(module: Sequence[str]) -> str:
    """The part (a key of LAYERS) that the module *module* belongs to."""
    if not module:
        return "__init__"
    if module[0] in SPLIT and len(module) > 1:
        return f"{module[0]}.{module[1]}"
    return module[0]


def _top(path: Path) -> str:
    return _part(_module(path))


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


def _is_module(module: Sequence[str]) -> bool:
    base = PACKAGE.joinpath(*module)
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def _type_checking_only(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:`` (never run)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return skip


def _imported_modules(path: Path, *, runtime: bool = False) -> list[tuple[tuple[str, ...], int]]:
    """(dotted module inside the package, line) of every package-internal
    import of *path*, module-level and function-level alike; ``from . import
    x`` names the module x when there is one. *runtime*: leave out the
    imports under ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel_parts = path.relative_to(PACKAGE).with_suffix("").parts
    pkg = list(rel_parts[:-1])  # the package "." means, for a module and an __init__ alike
    skip = _type_checking_only(tree) if runtime else set()
    found = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = [*base, *(node.module.split(".") if node.module else [])]
            elif node.module and node.module.split(".")[0] == "softbond":
                target = node.module.split(".")[1:]
            else:
                continue
            subs = [(*target, a.name) for a in node.names if _is_module((*target, a.name))]
            found += [(m, node.lineno) for m in subs] if subs else [(tuple(target), node.lineno)]
        elif isinstance(node, ast.Import):
            for a in node.names:
                mod = a.name.split(".")
                if mod[0] == "softbond" and len(mod) > 1:
                    found.append((tuple(mod[1:]), node.lineno))
    return found


def _imports(path: Path) -> list[tuple[str, int]]:
    """(part, line) of every package-internal import of *path* (``from softbond
    import __version__``, the package root's constant, not counted)."""
    return [(_part(m), line) for m, line in _imported_modules(path) if m]


def test_every_layer_is_a_real_part():
    parts = {_top(p) for p in FILES}
    assert not set(LAYERS) - parts, f"LAYERS names parts that do not exist: " \
        f"{sorted(set(LAYERS) - parts)}"


def _graph() -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    """module -> the modules it imports (run-time imports, functions' included)."""
    mods = {_module(p): p for p in FILES}
    graph: dict[tuple[str, ...], set[tuple[str, ...]]] = {}
    for mod, path in mods.items():
        targets = set()
        for target, _line in _imported_modules(path, runtime=True):
            while target and target not in mods:  # "from .x import name": the module x
                target = target[:-1]
            if target != mod:
                targets.add(target)
        graph[mod] = targets
    return graph


def _circles(graph) -> list[list[str]]:
    """The import circles of *graph*: its strongly connected components of
    more than one module (Tarjan's algorithm), each as dotted names."""
    index: dict = {}
    low: dict = {}
    stack: list = []
    on: set = set()
    out: list[list[str]] = []

    def visit(v):  # recursion depth <= number of modules (about 130)
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(".".join(("softbond", *w)))
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles_function_level_imports_included():
    circles = _circles(_graph())
    assert not circles, "import circles (function-level imports included): " + "; ".join(
        " <-> ".join(c) for c in circles)


def test_the_circle_finder_finds_a_function_level_circle():
    # the test above, on a graph with a circle that only a function-level import closes
    graph = {("a",): {("b",)}, ("b",): {("a",)}, ("c",): {("a",)}}
    assert _circles(graph) == [["softbond.a", "softbond.b"]]
    path = PACKAGE / "inputs" / "physical.py"  # imports consistency at module level
    assert ("inputs", "consistency") in {m for m, _ in _imported_modules(path)}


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
    """The tree in the tour's "Where things are" section (docs/tour.md)."""
    text = (SRC.parent / "docs" / "tour.md").read_text(encoding="utf-8")
    section = text.split("\n## Where things are\n", 1)[1].split("\n## ", 1)[0]
    return section.split("```text\n", 1)[1].split("```", 1)[0]


def test_readme_map_matches_the_tree():
    named = set(re.findall(r"(?<![\w/.])([A-Za-z_]\w*(?:\.py\b|/))", _readme_map()))
    # every top-level module and subpackage has a line in the map ...
    top = {p.name + "/" if p.is_dir() else p.name for p in PACKAGE.iterdir()
           if p.suffix == ".py" or (p / "__init__.py").exists()}
    unmapped = sorted(top - named - {"__init__.py", "__main__.py"})
    assert not unmapped, f"docs/tour.md 'Where things are' does not say where these are: {unmapped}"
    # ... and every file or folder the map names exists in the package
    tree = {p.name + "/" if p.is_dir() else p.name for p in PACKAGE.rglob("*")
            if "__pycache__" not in p.parts}
    stale = sorted(named - tree - {"src/", "softbond/"})
    assert not stale, f"docs/tour.md 'Where things are' names what is not in the tree: {stale}"
