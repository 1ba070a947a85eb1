"""Parameter files: TOML with units.

A parameter file describes an :class:`~softbond.inputs.experiments.Experiment`: the
dimensionless bond parameters, the physical scales (fitted, or from
molecular values) and the pulling velocity. Every physical value is a
string with a unit; dimensionless values are plain numbers::

    preset = "gelatin-5pct"        # optional base: any preset name

    [system]                       # fitted scales (paper's Fig 7)
    sigma_star = "1.77 kPa"        # stress scale sigma*
    V_star = "2.43e-4 m/s"         # velocity scale V*
    K_b = "230 kPa/m"              # block stiffness per area G/h

    [molecular]                    # molecular values (all optional)
    tau_w = "1 us"
    lambda_w = "1 nm"
    M = "0.1 mN/m"
    N0 = "1e16 m^-2"
    temperature = "298.15 K"       # or kT = "4.1e-21 J"

    [bonds]                        # dimensionless (docs/model.md)
    u_w = 1.0
    u_ws = 1.5                     # or u_s = u_w/u_ws
    t_wsw = 2.85
    tau_ws = 1.0
    lambda_ws = 2.5
    gamma_hat = 0.1895

    [experiment]
    V0 = "0.37 mm/s"               # or V0_hat = 1.52 (dimensionless)

Rules: without ``preset``, ``[bonds]`` must give all six parameters; with
one, any subset overrides it. The scales σ*, V* come from ``[system]``, or
else from the file's own complete ``[molecular]`` table (σ* = k_BT N0/λ_w,
V* = k_BT/(τ_w λ_w M)), or else from the preset; molecular values that do
not set the scales are estimates kept for the consistency report. Unknown
tables or keys, missing required keys, numbers without units, values of the
wrong dimension and malformed TOML raise :class:`~softbond.errors.ConfigError` naming the
file, the key and the reason.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from . import _toml
from ._pint import DIMENSIONS, to_si
from ._tables import Key, check_keys, fail, number, read_bonds, read_table
from .experiments import Experiment, experiment
from .molecular import MolecularParameters
from .params import StrongBondParams
from .physical import PhysicalSystem

__all__ = [
    "SECTIONS",
    "ParameterSpec",
    "dumps_config",
    "load_config",
    "loads_config",
    "parse_config",
]

#: table -> key -> dimension ("dimensionless": a plain TOML number).
SECTIONS: dict[str, dict[str, str]] = {
    "system": {"sigma_star": "stress", "V_star": "velocity", "K_b": "stiffness"},
    "molecular": {name: MolecularParameters.describe(name)[0]
                  for name in MolecularParameters.field_names()},
    "bonds": {name: "dimensionless" for name in (*StrongBondParams.field_names(), "u_s")},
    "experiment": {"V0": "velocity", "V0_hat": "dimensionless"},
}

#: top-level keys (not tables)
TOP_KEYS = ("preset", "description")

_NONNEGATIVE = {("molecular", "gamma"), ("molecular", "t_ws")}
_EXAMPLE = {"stress": "1.77 kPa", "velocity": "0.37 mm/s", "stiffness": "230 kPa/m",
            "time": "1 us", "length": "1 nm", "force per length": "0.1 mN/m",
            "areal density": "1e16 m^-2", "energy": "4.1e-21 J", "temperature": "298.15 K",
            "friction coefficient": "1e-10 N*s/m"}


@dataclass(frozen=True)
class ParameterSpec:
    """A parsed, unit-checked parameter file (values in SI), before it is
    combined with its preset.

    Attributes
    ----------
    source : str
        File name (or label) used in error messages.
    preset : str or None
        Base preset name.
    description : str
        Free text.
    tables : dict
        table -> key -> value (SI float; dimensionless numbers as floats).
    """

    source: str = "<parameters>"
    preset: str | None = None
    description: str = ""
    tables: Mapping[str, Mapping[str, float]] = field(default_factory=dict)

    def get(self, table: str) -> dict[str, float]:
        return dict(self.tables.get(table, {}))

    def updated(self, preset: str | None = None, **tables: Mapping[str, float]
                ) -> ParameterSpec:
        """A copy with *preset* replaced (if given) and keys of *tables*
        overriding this spec's (how command-line flags override a file)."""
        merged = {k: dict(v) for k, v in self.tables.items()}
        for name, values in tables.items():
            if name not in SECTIONS:
                raise ParameterError(f"unknown table {name!r}; allowed: {', '.join(SECTIONS)}")
            merged.setdefault(name, {}).update(values)
        return ParameterSpec(source=self.source, preset=preset or self.preset,
                             description=self.description, tables=merged)

    def build(self) -> Experiment:
        """Combine with the preset into an :class:`~softbond.inputs.experiments.Experiment`."""
        src = self.source
        base = experiment(self.preset) if self.preset else None

        # bonds
        bonds = self.get("bonds")
        if base is None:
            need = [k for k in StrongBondParams.field_names()
                    if k not in bonds and not (k == "u_ws" and "u_s" in bonds)]
            if need:
                raise fail(src, "bonds", f"missing {', '.join(need)} (without a preset, [bonds] "
                                            "must give all of "
                                            f"{', '.join(StrongBondParams.field_names())})")
        base_params = base.params if base is not None else StrongBondParams()
        _, params = read_bonds(src, "bonds", bonds, base_params)

        # molecular values: the preset's, overridden key by key
        mol_values: dict[str, Any] = {}
        base_sys = base.system if base is not None else None
        if base_sys is not None and base_sys.molecular is not None:
            mol_values.update(base_sys.molecular.to_dict())
            if "temperature" in mol_values:  # kT follows from it
                mol_values.pop("kT")
        file_mol = self.get("molecular")
        if "temperature" in file_mol and "kT" in file_mol:
            raise fail(src, "molecular", "give temperature or kT, not both")
        if "temperature" in file_mol:
            mol_values.pop("kT", None)
        if "kT" in file_mol:
            mol_values.pop("temperature", None)
        mol_values.update(file_mol)
        try:
            molecular = MolecularParameters.create(**mol_values) if mol_values else None
        except ParameterError as exc:
            raise fail(src, "molecular", str(exc)) from None

        # scales: the file's [system], else the file's complete [molecular], else the preset's
        sysv = self.get("system")
        K_b = sysv.get("K_b", base_sys.K_b if base_sys else None)
        core = ("tau_w", "lambda_w", "M", "N0")
        file_mol_complete = all(k in file_mol for k in core) and (
            "temperature" in file_mol or "kT" in file_mol)
        system = None
        if "sigma_star" in sysv or "V_star" in sysv:
            sigma = sysv.get("sigma_star", base_sys.sigma_star if base_sys else None)
            vstar = sysv.get("V_star", base_sys.V_star if base_sys else None)
            if sigma is None or vstar is None:
                missing = "V_star" if vstar is None else "sigma_star"
                raise fail(src, f"system.{missing}",
                            "missing (give both sigma_star and V_star, or neither and a complete "
                            "[molecular] table)")
            system = PhysicalSystem.from_scales(sigma, vstar, K_b, molecular=molecular)
        elif file_mol_complete:
            m = molecular
            system = PhysicalSystem(sigma_star=m.sigma_star, V_star=m.V_star, K_b=K_b,
                                    molecular=m, origin="molecular")
        elif base_sys is not None:
            system = PhysicalSystem.from_scales(base_sys.sigma_star, base_sys.V_star, K_b,
                                                molecular=molecular)
        elif file_mol:
            need = [k for k in core if k not in file_mol]
            if "temperature" not in file_mol and "kT" not in file_mol:
                need.append("temperature (or kT)")
            raise fail(src, "molecular",
                        f"missing {', '.join(need)} (needed for sigma_star and V_star when "
                        "[system] does not give them)")
        elif "K_b" in sysv:
            raise fail(src, "system.K_b", "given without scales: add sigma_star and V_star "
                                             "or a complete [molecular] table")

        # pulling velocity: a physical V0 is kept as measured
        expv = self.get("experiment")
        V0 = expv.get("V0")
        V0_hat = expv.get("V0_hat")
        if V0 is not None and V0_hat is not None:
            raise fail(src, "experiment", "give V0 (a velocity) or V0_hat (dimensionless), "
                                             "not both")
        if V0 is not None and system is None:
            raise fail(src, "experiment.V0", "a velocity with a unit needs physical scales "
                                                "([system] or [molecular]); give V0_hat instead")
        if V0 is None and V0_hat is None and base is not None:
            if base.V0 is not None and system is not None:
                V0 = base.V0
            else:
                V0_hat = base.V0_hat
        if V0_hat is not None and not V0_hat > 0:
            raise fail(src, "experiment.V0_hat", f"must be > 0; got {V0_hat!r}")
        name = Path(src).stem if src and not src.startswith("<") else (self.preset or "")
        note = self.description or (f"preset {self.preset}, changed by {src}"
                                    if base is not None and self.tables else
                                    (base.note if base is not None else ""))
        try:
            return Experiment.create(params, system, V0=V0, V0_hat=V0_hat, name=name, note=note)
        except ParameterError as exc:
            raise fail(src, "", str(exc)) from None


def _read_value(source: str, where: str, table_name: str, key: str, value: Any) -> float:
    """The value of *key* in *table_name* in SI: a plain number if dimensionless,
    else a string with a unit of the key's dimension, > 0 (or >= 0)."""
    dim = SECTIONS[table_name][key]
    if dim == "dimensionless":
        return number(source, where, value, finite=False)
    si = DIMENSIONS[dim][1]
    if isinstance(value, bool) or not isinstance(value, str):
        if isinstance(value, (int, float)):
            raise fail(source, where, f"the number {value!r} has no unit; write a {dim} as a "
                                      f"string with a unit, e.g. {key} = \"{value!r} {si}\" "
                                      f"if it is in SI")
        raise fail(source, where, f"must be a string with a unit (a {dim}, e.g. "
                                  f"\"{_EXAMPLE[dim]}\"); got {value!r}")
    try:
        v = to_si(value, dim, key)
    except ParameterError as exc:
        msg = str(exc)
        prefix = f"{key}: "
        raise fail(source, where, msg[len(prefix):] if msg.startswith(prefix) else msg) \
            from None
    if (table_name, key) in _NONNEGATIVE:
        if v < 0:
            raise fail(source, where, f"must be >= 0; got {value!r}")
    elif not v > 0:
        raise fail(source, where, f"must be > 0 (in {si}); got {value!r}")
    return v


def _keys(table_name: str) -> tuple[Key, ...]:
    """The declared keys of a table of a parameter file, each read with its unit."""
    def reader(key: str):
        return lambda source, where, value: _read_value(source, where, table_name, key, value)
    return tuple(Key(k, "any", what=dim, read=reader(k))
                 for k, dim in SECTIONS[table_name].items())


#: top-level keys: the preset (any experiment name) and free text
TOP = (Key("preset", "string", what="a preset name"), Key("description", "string"))


def parse_config(data: Mapping[str, Any], source: str = "<parameters>") -> ParameterSpec:
    """Check a TOML document's structure, keys and units; values to SI.

    Raises
    ------
    ConfigError
        Naming *source*, the table and key, and the reason.
    """
    check_keys(source, "", data, (*SECTIONS, *TOP_KEYS))
    tables = {name: read_table(source, name, data[name], _keys(name))
              for name in SECTIONS if name in data}
    top = read_table(source, "", {k: data[k] for k in TOP_KEYS if k in data}, TOP)
    preset_name = top.get("preset")
    if preset_name is not None:
        try:
            experiment(preset_name)
        except ParameterError as exc:
            raise fail(source, "preset", str(exc)) from None
    spec = ParameterSpec(source=source, preset=preset_name,
                         description=top.get("description", ""), tables=tables)
    if not (preset_name or tables.get("bonds") or tables.get("system")
            or tables.get("molecular")):
        raise fail(source, "", "nothing to read: give preset = \"NAME\" or a [bonds], "
                               "[system] or [molecular] table")
    return spec



def loads_config(text: str, source: str = "<string>") -> Experiment:
    """Read a parameter file's text; see the module docstring for the format."""
    return parse_config(_loads_toml(text, source), source).build()


def _loads_toml(text: str, source: str) -> dict[str, Any]:
    return _toml.loads(text, source)


def read_spec(path: str | os.PathLike[str]) -> ParameterSpec:
    """Read and check a parameter file without combining it with its preset
    (so that command-line values can override it first)."""
    source = os.fspath(path)
    text = _toml.read_text(path, "parameter file")
    return parse_config(_loads_toml(text, source), source)


def load_config(path: str | os.PathLike[str]) -> Experiment:
    """Read a parameter file (TOML with units) into an
    :class:`~softbond.inputs.experiments.Experiment`.

    Raises
    ------
    ConfigError
        Unreadable or malformed file, unknown or missing keys, a number
        without its unit, a value of the wrong dimension; the message names
        the file, the key and the reason.
    """
    return read_spec(path).build()


def _round15(value: float) -> float:
    """*value* to 15 significant digits: a product such as V0 = V̂0 V* is
    written 0.00037, not 0.00037000000000000005 (a relative change below
    5e-16, far inside every tolerance of the model)."""
    v = float(value)
    return float(f"{v:.15g}") if math.isfinite(v) else v


def _q(value: float, unit: str) -> str:
    v = _round15(value)
    return f"\"{v!r} {unit}\"" if unit else repr(v)


def dumps_config(exp: Experiment) -> str:
    """A parameter file (TOML) that :func:`loads_config` reads back into the
    same experiment; values written in SI with 15 significant digits
    (no floating-point noise such as 0.00037000000000000005)."""
    lines = ["# softbond parameter file (values in SI; any unit pint knows is accepted)"]
    if exp.note:
        lines.append(f"description = {_toml_str(exp.note)}")
    sysm = exp.system
    if sysm is not None:
        table = []
        if sysm.origin == "scales":  # molecular-origin scales are recomputed on reading
            table += [f"sigma_star = {_q(sysm.sigma_star, 'Pa')}",
                      f"V_star = {_q(sysm.V_star, 'm/s')}"]
        if sysm.K_b is not None:
            table.append(f"K_b = {_q(sysm.K_b, 'Pa/m')}")
        if table:
            lines += ["", "[system]", *table]
        if sysm.molecular is not None:
            mol = sysm.molecular.to_dict()
            if "temperature" in mol:
                mol.pop("kT")
            lines += ["", "[molecular]"]
            for k, v in mol.items():
                lines.append(f"{k} = {_q(v, DIMENSIONS[SECTIONS['molecular'][k]][1])}")
    lines += ["", "[bonds]"]
    for k, v in exp.params.to_dict().items():
        lines.append(f"{k} = {_toml_float(v)}")
    if exp.V0_hat is not None:
        lines += ["", "[experiment]"]
        if exp.V0 is not None:
            lines.append(f"V0 = {_q(exp.V0, 'm/s')}")
        else:
            lines.append(f"V0_hat = {_toml_float(exp.V0_hat)}")
    return "\n".join(lines) + "\n"


def _toml_float(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(_round15(v))


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
