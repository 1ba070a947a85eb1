"""The example files shipped in the package (softbond.example_data) and
``softbond examples``: the names are the files, the package's copy is the
repository's examples/ byte for byte, a copy never replaces a file, and a bad
name or directory is one error line with exit status 2."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import pytest

import softbond as sb

from clitools import run_cli

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
#: what the repository's examples/ holds besides scripts: data and TOML files
DATA = sorted(p.name for p in EXAMPLES.iterdir()
              if p.is_file() and p.suffix in (".csv", ".txt", ".toml"))


def test_names_are_the_data_files_of_examples():
    assert DATA  # the glob found the repository's files
    assert list(sb.example_names()) == DATA


@pytest.mark.parametrize("name", DATA)
def test_package_copy_is_identical_to_examples(name):
    # one copy of the data: make_synthetic.py and make_realistic.py write both
    assert sb.example_path(name).read_bytes() == (EXAMPLES / name).read_bytes()


def test_package_data_patterns_ship_every_example():
    # a non-editable install has them: pyproject's package-data matches each name
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = conf["tool"]["setuptools"]["package-data"]["softbond.example_data"]
    missing = [n for n in DATA if not any(fnmatch.fnmatch(n, p) for p in patterns)]
    assert not missing, missing


def test_example_path_is_a_readable_data_file():
    d = sb.read_relaxation(sb.example_path("relaxation_synthetic.csv"))
    assert d.V0 == pytest.approx(0.37e-3)     # its header says "# V0 = 0.37 mm/s"
    assert len(d.t) == 300


@pytest.mark.parametrize("bad", ["nope.csv", "examples/gelatin.toml", "../pyproject.toml",
                                 "__init__.py", "", 3])
def test_unknown_name_is_refused_with_the_list(bad):
    with pytest.raises(sb.ParameterError, match=r"the examples are gelatin\.toml, ") as info:
        sb.example_path(bad)
    assert "relaxation_synthetic.csv" in str(info.value) and info.value.key == "name"


def test_copy_writes_the_bytes_and_refuses_to_overwrite(tmp_path):
    out = sb.copy_example("gelatin_steady.csv", tmp_path)
    assert out == tmp_path / "gelatin_steady.csv"
    assert out.read_bytes() == (EXAMPLES / "gelatin_steady.csv").read_bytes()
    out.write_text("mine\n")
    with pytest.raises(sb.ParameterError, match="exists already"):
        sb.copy_example("gelatin_steady.csv", tmp_path)
    assert out.read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gelatin_steady.csv"]  # no temp
    with pytest.raises(sb.ParameterError, match="not an existing directory"):
        sb.copy_example("gelatin.toml", tmp_path / "missing")


def test_cli_lists_the_names():
    r = run_cli("examples")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.splitlines() == DATA


def test_cli_prints_the_path_and_copies(tmp_path):
    r = run_cli("examples", "gelatin.toml")
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()).read_bytes() == (EXAMPLES / "gelatin.toml").read_bytes()
    r = run_cli("examples", "gelatin_relax_0.37mms.csv", "--copy", ".", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    copy = tmp_path / "gelatin_relax_0.37mms.csv"
    assert copy.read_bytes() == (EXAMPLES / copy.name).read_bytes()
    # the copy reads back as the README's fit reads it (3 Pa noise: a few negatives)
    with pytest.warns(sb.SoftbondWarning, match="stresses are negative"):
        assert sb.read_relaxation(copy).V0 == pytest.approx(0.37e-3)


@pytest.mark.parametrize("args, needle", [
    (["examples", "nope.csv"], "example name: 'nope.csv' is not an example file; "
                               "the examples are gelatin.toml,"),
    (["examples", "nope.csv", "--copy", "."], "is not an example file"),
    (["examples", "--copy", "."], "--copy needs an example NAME (gelatin.toml,"),
    (["examples", "gelatin.toml", "--copy", "nodir"], "'nodir' is not an existing directory"),
    (["examples", "gelatin.toml", "--copy", "gelatin.toml"],
     "'gelatin.toml' is not an existing directory"),
    (["examples", "gelatin.toml", "--copy", "."], "'gelatin.toml' exists already"),
])
def test_cli_errors_exit_2_with_one_line_and_write_nothing(tmp_path, args, needle):
    (tmp_path / "gelatin.toml").write_text("mine\n")
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("softbond: error: "), r.stderr
    assert needle in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gelatin.toml"]
    assert (tmp_path / "gelatin.toml").read_text() == "mine\n"
