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
from ._tables import Key, bond_keys, catalog_key, check_keys, fail, join, read_table
from .catalog import CATALOG, quantities
from .experiments import Experiment, experiment
from .molecular import MolecularParameters
from .params import StrongBondParams
from .physical import PhysicalSystem

__all__ = [  # SECTIONS too, made when read (module __getattr__)
    "ParameterSpec",
    "dumps_config",
    "load_config",
    "loads_config",
    "parse_config",
    "sections",
]

def sections() -> dict[str, dict[str, str]]:
    """table -> key -> dimension ("dimensionless": a plain TOML value) of a
    parameter file, made from the catalog when called (its ``bonds``,
    ``experiment`` and ``system`` rows) and the molecular fields."""
    return {
        "system": {q.name: q.dimension for q in quantities("system")},
        "molecular": {name: MolecularParameters.describe(name)[0]
                      for name in MolecularParameters.field_names()},
        "bonds": {q.name: "dimensionless" for q in quantities("bonds")},
        "experiment": {"V0": "velocity",
                       **{q.name: "dimensionless" for q in quantities("experiment")}},
    }


def __getattr__(name: str):
    if name == "SECTIONS":  # the tables as they are now (a row added to the catalog shows)
        return sections()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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

    def get(self, table: str) -> dict[str, Any]:
        return dict(self.tables.get(table, {}))

    def with_preset(self, preset: str | None) -> ParameterSpec:
        """A copy whose base preset is *preset* (if given): ``--preset`` over a file."""
        return ParameterSpec(source=self.source, preset=preset or self.preset,
                             description=self.description, tables=self.tables)

    def build(self, flags: Mapping[str, tuple[Any, str]] | None = None) -> Experiment:
        """Combine with the preset (and command-line values) into an
        :class:`~softbond.inputs.experiments.Experiment`.

        *flags* maps a catalog name to ``(value, flag)``: values given on the
        command line, which override the file's (each checked once, by its
        catalog row, the message naming the flag). The experiment's
        :meth:`~softbond.inputs.experiments.Experiment.provenance` says where
        each value came from: the flag, the file, the preset or the default.
        """
        flags = dict(flags or {})
        src = self.source
        base = experiment(self.preset) if self.preset else None
        sources: dict[str, str] = {}

        def given(table: str, values: Mapping[str, Any]) -> None:
            for k in values:
                sources[CATALOG[k].sets or k if k in CATALOG else k] = f"file {src} [{table}]"

        def flagged(group: str) -> dict[str, Any]:
            """The flags' values of *group* (a bond parameter is checked when the
            parameters are made, the others here, each once, by its row)."""
            out = {k: v for k, (v, _f) in flags.items() if CATALOG[k].group == group}
            for k in out:
                sources[CATALOG[k].sets or k] = f"flag {flags[k][1]}"
                if group != "bonds":
                    out[k] = check_flag(CATALOG[k], out[k], flags[k][1])
            return out

        # bonds: the preset's, then the file's, then the flags'
        bonds = self.get("bonds")
        bond_flags = flagged("bonds")
        if base is None:
            need = [k for k in StrongBondParams.field_names()
                    if k not in bonds and k not in bond_flags
                    and not (k == "u_ws" and ("u_s" in bonds or "u_s" in bond_flags))]
            if need:
                raise fail(src, "bonds", f"missing {', '.join(need)} (without a preset, [bonds] "
                                            "must give all of "
                                            f"{', '.join(StrongBondParams.field_names())})")
        params = base.params if base is not None else StrongBondParams()
        params = _replace(src, "bonds", params, bonds)
        given("bonds", bonds)
        params = apply_flags(params, bond_flags, flags)

        system = self._system(base, flagged("system"))
        given("system", self.get("system"))
        V0, V0_hat, kappa, extra = self._experiment(base, system, flagged("experiment"))
        given("experiment", self.get("experiment"))
        for name, where in (base.sources.items() if base is not None else ()):
            sources.setdefault(name, where)  # the preset's values that stayed
        if "V0" in sources:
            sources["V0_hat"] = sources.pop("V0")
        name = Path(src).stem if src and not src.startswith("<") and src != "command line" \
            else (self.preset or "")
        note = self.description or (f"preset {self.preset}, changed by {src}"
                                    if base is not None and (self.tables or flags) else
                                    (base.note if base is not None else ""))
        try:
            return Experiment.create(params, system, V0=V0, V0_hat=V0_hat, name=name, note=note,
                                     kappa=kappa, sources=sources, extra=extra)
        except ParameterError as exc:
            raise fail(src, "", str(exc)) from None

    def _system(self, base: Experiment | None, flags: Mapping[str, float]):
        """The PhysicalSystem (or None): the file's
        [system] (with the flags' scales over it), else its complete
        [molecular] table, else the preset's scales."""
        src = self.source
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

        sysv = {**self.get("system"), **flags}
        K_b = sysv.get("K_b", base_sys.K_b if base_sys else None)
        core = ("tau_w", "lambda_w", "M", "N0")
        file_mol_complete = all(k in file_mol for k in core) and (
            "temperature" in file_mol or "kT" in file_mol)
        if "sigma_star" in sysv or "V_star" in sysv:
            sigma = sysv.get("sigma_star", base_sys.sigma_star if base_sys else None)
            vstar = sysv.get("V_star", base_sys.V_star if base_sys else None)
            if sigma is None or vstar is None:
                missing = "V_star" if vstar is None else "sigma_star"
                raise fail(src, f"system.{missing}",
                           "missing (give both sigma_star and V_star, or neither and a complete "
                           "[molecular] table)")
            return PhysicalSystem.from_scales(sigma, vstar, K_b, molecular=molecular)
        if file_mol_complete:
            m = molecular
            return PhysicalSystem(sigma_star=m.sigma_star, V_star=m.V_star, K_b=K_b,
                                  molecular=m, origin="molecular")
        if base_sys is not None:
            return PhysicalSystem.from_scales(base_sys.sigma_star, base_sys.V_star, K_b,
                                              molecular=molecular)
        if file_mol:
            need = [k for k in core if k not in file_mol]
            if "temperature" not in file_mol and "kT" not in file_mol:
                need.append("temperature (or kT)")
            raise fail(src, "molecular",
                       f"missing {', '.join(need)} (needed for sigma_star and V_star when "
                       "[system] does not give them)")
        if "K_b" in sysv:
            raise fail(src, "system.K_b", "given without scales: add sigma_star and V_star "
                                          "or a complete [molecular] table")
        return None

    def _experiment(self, base: Experiment | None, system, flags: Mapping[str, Any]):
        """(V0 [m/s] or None, V0_hat or None, kappa or None, the other values)
        of the [experiment] table (each value checked by its catalog row), the
        flags over it."""
        src = self.source
        expv = self.get("experiment")
        for k, v in expv.items():
            if k in CATALOG:
                try:
                    CATALOG[k].check(v)
                except ParameterError as exc:
                    raise fail(src, join("experiment", k), exc.reason, v) from None
        expv.update(flags)
        V0, V0_hat, kappa = expv.get("V0"), expv.get("V0_hat"), expv.get("kappa")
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
        extra = {k: v for k, v in expv.items() if k not in ("V0", "V0_hat", "kappa")}
        return V0, V0_hat, kappa, extra


def _replace(source: str, table: str, params: StrongBondParams, values: Mapping[str, Any]
             ) -> StrongBondParams:
    """*params* with a file table's values (checked once, by the catalog rows;
    a refusal names the key path)."""
    if not values:
        return params
    try:
        return params.replace(_source=f"[{table}]", **values)
    except ParameterError as exc:
        where = join(table, exc.key) if exc.key in values else table
        raise fail(source, where, str(exc), exc.value) from None


def check_flag(q, value: Any, flag: str) -> Any:
    """*value* of the flag *flag* checked by its catalog row *q* (once)."""
    try:
        return q.check(value)
    except ParameterError as exc:
        raise ParameterError(f"{flag}: {exc}", key=q.name, value=value, reason=exc.reason,
                             source="command line") from None


def apply_flags(params: StrongBondParams, values: Mapping[str, Any],
                   flags: Mapping[str, tuple[Any, str]]) -> StrongBondParams:
    """*params* with the command line's values (checked once; a refusal names the flag)."""
    if not values:
        return params
    try:
        return params.replace(**values)
    except ParameterError as exc:
        flag = flags[exc.key][1] if exc.key in flags else "the command line"
        raise ParameterError(f"{flag}: {exc}", key=exc.key, value=exc.value,
                             reason=exc.reason, source="command line") from None


def _read_value(source: str, where: str, dim: str, key: str, value: Any, *,
                nonneg: bool = False) -> float:
    """The value of *key* (of dimension *dim*) in SI: a string with a unit,
    > 0 (or >= 0 when *nonneg*)."""
    si = DIMENSIONS[dim][1]
    if isinstance(value, bool) or not isinstance(value, str):
        if isinstance(value, (int, float)):
            raise fail(source, where, f"the number {value!r} has no unit; write a {dim} as a "
                                      f"string with a unit, e.g. {key} = \"{value!r} {si}\" "
                                      f"if it is in SI", value)
        raise fail(source, where, f"must be a string with a unit (a {dim}, e.g. "
                                  f"\"{_EXAMPLE[dim]}\"); got {value!r}", value)
    try:
        v = to_si(value, dim, key)
    except ParameterError as exc:
        raise fail(source, where, exc.reason, value) from None
    if nonneg:
        if v < 0:
            raise fail(source, where, f"must be >= 0; got {value!r}", value)
    elif not v > 0:
        raise fail(source, where, f"must be > 0 (in {si}); got {value!r}", value)
    return v


def _keys(table_name: str) -> tuple[Key, ...]:
    """The declared keys of a table of a parameter file: the catalog's rows
    (dimensionless ones a plain TOML value of their kind) and the molecular
    fields, each physical value read with its unit."""
    def reader(key: str, dim: str):
        nonneg = (table_name, key) in _NONNEGATIVE
        return lambda source, where, value: _read_value(source, where, dim, key, value,
                                                        nonneg=nonneg)
    if table_name == "bonds":
        return bond_keys()
    keys = []
    for k, dim in sections()[table_name].items():
        if dim == "dimensionless":
            keys.append(catalog_key(CATALOG[k]))
        else:
            keys.append(Key(k, "any", what=dim, read=reader(k, dim)))
    return tuple(keys)


#: top-level keys: the preset (any experiment name) and free text
TOP = (Key("preset", "string", what="a preset name"), Key("description", "string"))


def parse_config(data: Mapping[str, Any], source: str = "<parameters>") -> ParameterSpec:
    """Check a TOML document's structure, keys and units; values to SI.

    Raises
    ------
    ConfigError
        Naming *source*, the table and key, and the reason.
    """
    tables_of = sections()
    check_keys(source, "", data, (*tables_of, *TOP_KEYS))
    tables = {name: read_table(source, name, data[name], _keys(name))
              for name in tables_of if name in data}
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
    """Read a parameter file's text; see the module docstring for the format.

    Raises
    ------
    ParameterError
        If *text* is not a string.
    ConfigError
        As :func:`load_config`.
    """
    if not isinstance(text, str):
        raise ParameterError(f"loads_config takes the text of a parameter file (a str); "
                             f"got {type(text).__name__}", value=text)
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
    (no floating-point noise such as 0.00037000000000000005).

    Raises
    ------
    ParameterError
        If *exp* is not an :class:`~softbond.inputs.experiments.Experiment`.
    """
    if not isinstance(exp, Experiment):
        raise ParameterError(f"dumps_config takes a softbond.Experiment; got "
                             f"{type(exp).__name__}", value=exp)
    molecular_dims = sections()["molecular"]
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
                lines.append(f"{k} = {_q(v, DIMENSIONS[molecular_dims[k]][1])}")
    lines += ["", "[bonds]"]
    for k, v in exp.params.to_dict().items():  # the kinetics keys only where not the paper's
        text = _toml_str(v) if isinstance(v, str) else str(v) if isinstance(v, int) \
            else _toml_float(v)
        lines.append(f"{k} = {text}")
    table = []
    if exp.V0_hat is not None:
        if exp.V0 is not None:
            table.append(f"V0 = {_q(exp.V0, 'm/s')}")
        else:
            table.append(f"V0_hat = {_toml_float(exp.V0_hat)}")
    own_kappa = sysm.kappa if sysm is not None and sysm.has_kappa else None
    if exp.kappa is not None and exp.kappa != own_kappa:  # the system's is recomputed
        table.append(f"kappa = {_toml_float(exp.kappa)}")
    if table:
        lines += ["", "[experiment]", *table]
    return "\n".join(lines) + "\n"


def _toml_float(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(_round15(v))


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
