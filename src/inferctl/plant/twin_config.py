"""Every parameter of the digital twin from a nested mapping (the ``[twin.params]`` table).

The keys are the fields of :class:`~inferctl.plant.twin.TwinParams`; the nested ones
(``material``, ``geometry``) are sub-tables, e.g. ``[twin.params.material]
youngs_modulus_pa = 2.1e11``.  Each value is checked against its specification (type,
range, length of a tuple) before anything is built, and the error names the dotted key.
:func:`twin_param_docs` gives the documentation of every key (``inferctl config`` prints it).
SI units throughout (m, kg, Pa, N, A, s, Hz).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from inferctl.errors import DataError
from inferctl.plant.beam import BeamGeometry, Material
from inferctl.plant.twin import TwinParams

__all__ = ["TWIN_PARAM_SPECS", "ParamSpec", "twin_param_docs", "twin_params_from_mapping"]


@dataclass(frozen=True)
class ParamSpec:
    """Specification of one twin parameter.

    Attributes
    ----------
    kind : str
        ``"float"``, ``"int"`` or ``"floats"`` (a tuple of floats).
    lo, hi : float
        Closed range of the value (of every element for ``"floats"``).
    length : int or None
        Required length of a tuple (``None``: any length, for ``"floats"``).
    doc : str
        One line: meaning and unit.
    """

    kind: str
    lo: float
    hi: float
    length: int | None
    doc: str


def _f(lo: float, hi: float, doc: str) -> ParamSpec:
    return ParamSpec("float", lo, hi, None, doc)


def _i(lo: float, hi: float, doc: str) -> ParamSpec:
    return ParamSpec("int", lo, hi, None, doc)


def _t(n: int | None, lo: float, hi: float, doc: str) -> ParamSpec:
    return ParamSpec("floats", lo, hi, n, doc)


#: Specification of every key of ``[twin.params]`` (dotted names for the nested tables).
TWIN_PARAM_SPECS: dict[str, ParamSpec] = {
    "geometry.length_m": _f(0.05, 10.0, "beam length in m (thesis 0.5 m)"),
    "geometry.width_m": _f(1e-3, 1.0, "beam width in m (thesis 20 mm)"),
    "geometry.thickness_m": _f(1e-4, 0.1, "beam thickness in m, bending axis (thesis 2 mm)"),
    "material.youngs_modulus_pa": _f(1e8, 1e13, "Young's modulus E in Pa (fitted 194.8 GPa); "
                                     "stiffness scales all flexible modes by sqrt(E)"),
    "material.density_kg_m3": _f(10.0, 1e5, "mass density rho in kg/m^3 (steel 7850)"),
    "added_mass_per_length_kg_m": _f(0.0, 100.0, "non-structural distributed mass in kg/m"),
    "n_elements": _i(4, 400, "Hermite beam elements of the twin's FEM (50)"),
    "f_max_hz": _f(1.0, 1e6, "keep modes up to this frequency in Hz (5 kHz, for aliasing)"),
    "mass_outer_kg": _f(0.0, 100.0, "moving mass at a1/s1 and a3/s3 in kg"),
    "mass_middle_kg": _f(0.0, 100.0, "moving mass at a2/s2 in kg"),
    "mass_clamp_kg": _f(0.0, 100.0, "mass of each leaf-spring clamp in kg"),
    "spring_positions_m": _t(2, 0.0, 10.0, "positions of the two leaf springs in m"),
    "spring_k_trans_n_m": _f(0.0, 1e9, "translational stiffness per leaf spring in N/m"),
    "spring_k_rot_nm_rad": _f(0.0, 1e9, "rotational stiffness per leaf spring in N m/rad"),
    "zeta_suspension": _f(0.0, 1.0, "damping ratio of the two suspension modes (0.02)"),
    "zeta_flexible": _f(0.0, 1.0, "damping ratio of the flexible modes (0.008)"),
    "zeta_flexible_modes": _t(None, 0.0, 1.0, "damping ratio per flexible mode, ascending "
                              "(suspension and bracket excluded); the rest keep zeta_flexible"),
    "force_constant_n_a": _f(1e-6, 1e3, "actuator force constant in N/A (0.05)"),
    "actuator_positions_m": _t(3, 0.0, 10.0, "positions of a1, a2, a3 in m"),
    "actuator_gains": _t(3, 0.0, 10.0, "relative gains of a1, a2, a3 (mismatch, 1.03/1/0.97)"),
    "sensor_positions_m": _t(3, 0.0, 10.0, "positions of s1, s2, s3 in m"),
    "sensor_gains": _t(3, 0.0, 10.0, "relative gains of s1, s2, s3 (1.01/0.995/0.99)"),
    "sensor_offsets_m": _t(3, -1.0, 1.0, "constant offsets of s1, s2, s3 in m (0)"),
    "bracket_x_m": _f(0.0, 10.0, "position of the loose bracket in m"),
    "bracket_mass_kg": _f(0.0, 10.0, "bracket mass in kg (0 removes it)"),
    "bracket_freq_hz": _f(1e-3, 1e5, "bracket spring tuned to this frequency in Hz (130)"),
    "bracket_zeta": _f(0.0, 1.0, "damping ratio of the bracket mode"),
    "bracket_k3_n_m3": _f(0.0, 1e20, "cubic (hardening) bracket stiffness in N/m^3; 0: linear"),
    "bracket_k3_cap": _f(1e-6, 1e6, "saturation of the cubic secant stiffness (x linear)"),
    "n_substeps": _i(1, 1000, "sub-steps per sample of the nonlinear spring"),
    "nl_modes_max_hz": _f(0.0, 1e6, "nonlinear force projected on modes up to this (Hz)"),
    "ts_s": _f(1e-6, 1.0, "sampling time in s (1 ms)"),
    "delay_samples": _i(0, 100, "computational delay of the real-time target in samples (1)"),
    "quantization_m": _f(0.0, 1e-2, "sensor resolution in m (0.25 um); 0 disables"),
    "noise_std_m": _f(0.0, 1e-2, "white sensor noise per sensor in m (0.12 um)"),
    "drift_std_m": _f(0.0, 1e-2, "coloured sensor drift std in m (0.03 um)"),
    "drift_corner_hz": _f(1e-6, 1e3, "corner of the drift low-pass in Hz (0.5)"),
}

_NESTED = {"geometry": BeamGeometry, "material": Material}


def _default_of(key: str) -> Any:
    p = TwinParams()
    obj: Any = p
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


def twin_param_docs() -> dict[str, str]:
    """Documentation of every key of ``[twin.params]``: meaning, unit, default and range.

    Returns
    -------
    dict
        ``{"material.youngs_modulus_pa": "...", ...}`` in the order of
        :data:`TWIN_PARAM_SPECS` (dotted names for the nested tables).

    Examples
    --------
    >>> docs = twin_param_docs()
    >>> "default 1" in docs["delay_samples"], len(docs) == len(TWIN_PARAM_SPECS)
    (True, True)
    """
    out = {}
    for key, s in TWIN_PARAM_SPECS.items():
        kind = {"float": "float", "int": "int"}.get(s.kind, f"list of {s.length or 'any number of'} "
                                                     "floats")
        default = _default_of(key)
        if isinstance(default, tuple):
            default = list(default)
        out[key] = f"{s.doc}; {kind}, default {default}, range [{s.lo:g}, {s.hi:g}]"
    return out


def _check_value(key: str, spec: ParamSpec, val: Any) -> Any:
    where = f"twin.params.{key}"
    if spec.kind == "floats":
        if not isinstance(val, (list, tuple)):
            raise DataError(f"{where} must be a list of numbers, got {val!r}")
        if spec.length is not None and len(val) != spec.length:
            raise DataError(f"{where} must have {spec.length} elements, got {len(val)}: {val!r}")
        return tuple(_check_value(f"{key}[{i}]", replace(spec, kind="float"), v)
                     for i, v in enumerate(val))
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        raise DataError(f"{where} must be a number, got {val!r}")
    if spec.kind == "int" and (isinstance(val, float) and not val.is_integer()):
        raise DataError(f"{where} must be an integer, got {val!r}")
    if not (math.isfinite(val) and spec.lo <= val <= spec.hi):
        raise DataError(f"{where} = {val!r} is outside its range [{spec.lo:g}, {spec.hi:g}] "
                        f"({spec.doc})")
    return int(val) if spec.kind == "int" else float(val)


def _flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in values.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            if k not in _NESTED or prefix:
                raise DataError(f"twin.params.{key} is not a table; tables are {sorted(_NESTED)}")
            out.update(_flatten(v, f"{key}."))
        else:
            out[key] = v
    return out


def twin_params_from_mapping(values: Mapping[str, Any], base: TwinParams | None = None) -> TwinParams:
    """Twin parameters with the given keys set, every value checked first.

    Parameters
    ----------
    values : Mapping
        The ``[twin.params]`` table: field names of :class:`TwinParams`, with ``material`` and
        ``geometry`` as sub-tables (or dotted keys ``"material.density_kg_m3"``).
    base : TwinParams, optional
        The parameters to start from (default: the nominal twin).

    Returns
    -------
    TwinParams
        The parameters.

    Raises
    ------
    DataError
        For an unknown key (the message lists the known ones), a wrong type, a value out of
        range or a list of the wrong length; the message names the dotted key.

    Examples
    --------
    >>> p = twin_params_from_mapping({"material": {"density_kg_m3": 8000.0}, "delay_samples": 2})
    >>> p.material.density_kg_m3, p.delay_samples, p.material.youngs_modulus_pa
    (8000.0, 2, 194800000000.0)
    """
    flat = _flatten(values)
    checked: dict[str, Any] = {}
    for key, val in flat.items():
        spec = TWIN_PARAM_SPECS.get(key)
        if spec is None:
            raise DataError(f"twin.params.{key} is not a parameter of the twin; known keys are "
                            f"{sorted(TWIN_PARAM_SPECS)} (see 'inferctl config')")
        checked[key] = _check_value(key, spec, val)
    p = base if base is not None else TwinParams()
    top: dict[str, Any] = {}
    for name, cls in _NESTED.items():
        sub = {k.split(".", 1)[1]: v for k, v in checked.items() if k.startswith(f"{name}.")}
        if sub:
            top[name] = replace(getattr(p, name), **sub) if isinstance(getattr(p, name), cls) \
                else cls(**sub)
    top.update({k: v for k, v in checked.items() if "." not in k})
    return replace(p, **top)
