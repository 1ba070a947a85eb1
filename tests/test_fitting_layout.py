"""The fitting package's size rules (issue 14): modules under 600 lines,
functions under 100 lines of code (the docstring not counted)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "src" / "softbond" / "fitting"
FILES = sorted(PACKAGE.glob("*.py"))


def _code_lines(node: ast.FunctionDef) -> int:
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        doc = body[0].end_lineno - body[0].lineno + 1
    else:
        doc = 0
    return node.end_lineno - node.lineno + 1 - doc


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_sizes(path):
    text = path.read_text()
    assert len(text.splitlines()) <= 600, f"{path.name}: {len(text.splitlines())} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            assert _code_lines(node) <= 100, f"{path.name}: {node.name}() {_code_lines(node)}"


def test_no_parallel_parameter_structures():
    # the dead helpers of the one-file module stay gone
    text = "\n".join(p.read_text() for p in FILES)
    assert "_default_bounds" not in text
    assert "def to_json" not in text  # FitResult uses TableResult.to_json
