"""Every ```python and ```bash block of README.md and docs/*.md|rst runs as
pasted, in a fresh temporary directory: an empty one for README.md (a user's
own directory: its commands get their files by name, ``softbond examples NAME
--copy .``), one holding a copy of ``examples/`` for the docs pages (whose
blocks name ``examples/...`` files, as a clone has them).

Per file, the shell blocks run first, each through ``bash -e -o pipefail``,
in order; then the Python blocks, in order, in one interpreter session (a
name defined in one block is known in the next). A block whose first line
is the comment ``# (not run by tests/test_readme.py: REASON)`` is skipped:
the few that install packages, start servers or run long jobs. reST files
use ``.. code-block:: python`` / ``bash`` for the same blocks.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SKIP = re.compile(r"^\s*#\s*\(not run by tests/test_readme\.py: [^)]+\)")
README = ROOT / "README.md"
FILES = [README, *sorted((ROOT / "docs").glob("*.md")),
         *sorted((ROOT / "docs").glob("*.rst"))]

pytestmark = pytest.mark.slow


def markdown_blocks(text: str) -> list[tuple[int, str, str]]:
    """(line number, language, code) of each fenced ```python / ```bash block."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = re.match(r"^(`{3,})\s*(python|bash)\s*$", lines[i])
        if not m:
            i += 1
            continue
        fence, lang, start = m.group(1), m.group(2), i + 1
        j = start
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        out.append((start + 1, lang, "\n".join(lines[start:j]) + "\n"))
        i = j + 1
    return out


def rst_blocks(text: str) -> list[tuple[int, str, str]]:
    """(line number, language, code) of each ``.. code-block:: python|bash``."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = re.match(r"^(\s*)\.\. code-block::\s*(python|bash)\s*$", lines[i])
        if not m:
            i += 1
            continue
        indent, lang = len(m.group(1)), m.group(2)
        j = i + 1
        while j < len(lines) and (not lines[j].strip() or lines[j].lstrip().startswith(":")):
            j += 1
        start, body = j, []
        while j < len(lines) and (not lines[j].strip()
                                  or len(lines[j]) - len(lines[j].lstrip()) > indent):
            body.append(lines[j])
            j += 1
        out.append((start + 1, lang, textwrap.dedent("\n".join(body)).strip("\n") + "\n"))
        i = j
    return out


def blocks(path: Path) -> list[tuple[int, str, str]]:
    text = path.read_text(encoding="utf-8")
    found = rst_blocks(text) if path.suffix == ".rst" else markdown_blocks(text)
    return [b for b in found if not SKIP.match(b[2])]


#: runs the Python blocks in one namespace, naming the block that fails
_DRIVER = r"""
import json, sys, traceback
blocks = json.load(open(sys.argv[1], encoding="utf-8"))
ns = {"__name__": "__main__"}
for line, code in blocks:
    try:
        exec(compile(code, f"{sys.argv[2]}:{line}", "exec"), ns)
    except BaseException:
        traceback.print_exc()
        print(f"FAILED: the python block at {sys.argv[2]}:{line}", file=sys.stderr)
        sys.exit(1)
"""


def _env() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    # the console script next to this interpreter (an activated venv has it on PATH)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


@pytest.mark.parametrize("path", [f for f in FILES if blocks(f)],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_blocks_run_as_pasted(path, tmp_path):
    if path != README:  # README.md's blocks run in an empty directory
        shutil.copytree(ROOT / "examples", tmp_path / "examples")
    name = str(path.relative_to(ROOT))
    found = blocks(path)
    for line, lang, code in found:
        if lang != "bash":
            continue
        proc = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", code], cwd=tmp_path,
                              env=_env(), capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, (f"the bash block at {name}:{line} failed "
                                      f"({proc.returncode}):\n{code}\n{proc.stderr[-3000:]}")
    py = [(line, code) for line, lang, code in found if lang == "python"]
    if py:
        (tmp_path / "_blocks.json").write_text(json.dumps(py), encoding="utf-8")
        proc = subprocess.run([sys.executable, "-c", _DRIVER, "_blocks.json", name],
                              cwd=tmp_path, env=_env(), capture_output=True, text=True,
                              timeout=900)
        assert proc.returncode == 0, proc.stderr[-4000:]


def test_extraction_and_skip_convention():
    md = ("x\n```python\na = 1\n```\n```bash\n# (not run by tests/test_readme.py: slow)\n"
          "sleep 1000\n```\n````bash\necho ok\n````\n```toml\nk = 1\n```\n")
    found = markdown_blocks(md)
    assert [(ln, lang) for ln, lang, _ in found] == [(3, "python"), (6, "bash"), (10, "bash")]
    assert SKIP.match(found[1][2]) and not SKIP.match(found[2][2])
    rst = "T\n=\n\n.. code-block:: python\n   :caption: c\n\n   a = 1\n   b = 2\n\nafter\n"
    assert rst_blocks(rst) == [(7, "python", "a = 1\nb = 2\n")]


def test_readme_blocks_need_no_examples_folder():
    # the README's commands run from any directory: no path into the repository
    code = "".join(c for _, _, c in blocks(README))
    assert "examples/" not in code and "softbond examples " in code


def test_readme_test_command_is_what_ci_runs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    m = re.search(r"^(python -m pip install \S+ && python -m pytest( -n auto)?)(?=\s)", readme,
                  re.M)
    assert m and m.group(1) == ci.strip()
