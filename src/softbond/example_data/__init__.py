"""The example data files, shipped inside the package and reachable by name.

The relaxation and steady friction files (synthetic: the model plus noise,
their headers say how they were made), the parameter files, protocols and
sweep specifications that the README and the documentation use live in this
folder of the installed package, so their commands run in any directory:
``softbond examples NAME --copy .`` (or :func:`copy_example`) puts one in the
working directory, :func:`example_path` gives its path in the package.

The repository's ``examples/`` folder holds the same files beside the
scripts that make them (``examples/make_synthetic.py``,
``examples/make_realistic.py`` write both copies); ``tests/test_examples.py``
checks that the two copies are identical.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

from ..errors import ParameterError

__all__ = ["copy_example", "example_names", "example_path"]

#: the folder of the files (this package's own)
_HERE = Path(__file__).resolve().parent
#: the kinds of file shipped: data (CSV, text) and TOML (parameters, protocols, sweeps)
_SUFFIXES = (".csv", ".txt", ".toml")


def example_names() -> tuple[str, ...]:
    """The names of the example files shipped with softbond, sorted.

    Returns
    -------
    tuple of str
        File names such as ``"gelatin_relax_0.37mms.csv"``, each a valid
        argument of :func:`example_path` and :func:`copy_example`.

    Examples
    --------
    >>> import softbond as sb
    >>> "gelatin_relax_0.37mms.csv" in sb.example_names()
    True
    """
    return tuple(sorted(p.name for p in _HERE.iterdir()
                        if p.suffix in _SUFFIXES and p.is_file()))


def example_path(name: str) -> Path:
    """The path of one example file inside the installed package.

    Parameters
    ----------
    name : str
        A name from :func:`example_names` (the file name, no folder).

    Returns
    -------
    pathlib.Path
        The file in the package: read it, or copy it (:func:`copy_example`)
        to edit it.

    Raises
    ------
    ParameterError
        If *name* is not one of :func:`example_names` (the message lists them).

    Examples
    --------
    >>> import softbond as sb
    >>> d = sb.read_relaxation(sb.example_path("relaxation_synthetic.csv"))
    >>> len(d.t), d.V0
    (300, 0.00037)
    """
    names = example_names()
    if not isinstance(name, str) or name not in names:
        raise ParameterError(f"example name: {name!r} is not an example file; "
                             f"the examples are {', '.join(names)}", key="name", value=name)
    return _HERE / name


def copy_example(name: str, directory: str | os.PathLike[str] = ".") -> Path:
    """Copy one example file into *directory*, never over an existing file.

    Parameters
    ----------
    name : str
        A name from :func:`example_names`.
    directory : str or path-like, default "."
        An existing directory; the copy is ``directory/name``.

    Returns
    -------
    pathlib.Path
        The path of the copy.

    Raises
    ------
    ParameterError
        If *name* is not an example, *directory* is not an existing directory,
        or ``directory/name`` exists already (it is left as it was).

    Notes
    -----
    The copy is written to a temporary file beside the target and linked into
    place only if no file of that name exists by then, so an interrupted copy
    leaves no partial file and a file that appears meanwhile is not replaced.
    """
    source = example_path(name)
    folder = Path(directory)
    if not folder.is_dir():
        raise ParameterError(f"directory: {str(folder)!r} is not an existing directory",
                             key="directory", value=str(folder))
    target = folder / name
    if target.exists() or target.is_symlink():
        raise ParameterError(f"{str(target)!r} exists already; softbond does not overwrite "
                             "it (remove it, or copy into another directory)",
                             key="directory", value=str(folder))
    tmp = folder / f".{name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        tmp.write_bytes(source.read_bytes())
        try:
            os.link(tmp, target)  # fails if target exists: no overwrite, even in a race
        except FileExistsError:
            raise ParameterError(f"{str(target)!r} exists already; softbond does not "
                                 "overwrite it", key="directory", value=str(folder)) from None
        except OSError:  # a file system without hard links
            if target.exists():
                raise ParameterError(f"{str(target)!r} exists already; softbond does not "
                                     "overwrite it", key="directory",
                                     value=str(folder)) from None
            os.replace(tmp, target)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    return target
