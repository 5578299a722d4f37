"""Sweep specification: a TOML of variants of the run configuration (``inferctl sweep``).

A sweep file has a ``[sweep]`` table and any of

- ``[[sweep.axis]]`` with ``key`` (a dotted configuration key such as
  ``"twin.params.material.youngs_modulus_pa"``) and ``values``: the variants are the
  Cartesian product of all axes (``seeds = [...]`` adds the master seed as an axis);
- ``[[sweep.variant]]`` with ``name`` and ``set`` (a table of dotted keys): one variant each
  (listed variants come first, then the product).

``[sweep.base]`` holds dotted keys applied to every variant (e.g. a shorter experiment),
``sweep.config`` a base configuration file (relative to the sweep file).  Each variant is
validated by :func:`~inferctl.pipeline.config.load_config` before anything runs, so a typo
fails the whole sweep at once, with the variant's name.

Example::

    [sweep]
    name = "damping"
    seeds = [2010, 2011]
    [sweep.base]
    "experiment.duration_s" = 300.0
    [[sweep.axis]]
    key = "twin.params.zeta_flexible"
    values = [0.002, 0.008, 0.016]
"""

from __future__ import annotations

import itertools
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inferctl.errors import DataError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.stages import twin_params

__all__ = ["SweepSpec", "Variant", "load_sweep"]


@dataclass(frozen=True)
class Variant:
    """One variant of a sweep.

    Attributes
    ----------
    name : str
        File-system safe name (its output folder).
    values : dict
        The swept values, by dotted key (the summary's columns).
    overrides : dict
        Dotted keys of the base and of the variant, merged (variant last).
    """

    name: str
    values: dict[str, Any]
    overrides: dict[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep.

    Attributes
    ----------
    name : str
        Name of the sweep.
    config_path : Path or None
        Base configuration file.
    variants : tuple of Variant
        The variants, in order.
    swept_keys : tuple of str
        Every dotted key that varies (figure axes).
    """

    name: str
    config_path: Path | None
    variants: tuple[Variant, ...]
    swept_keys: tuple[str, ...]


def nested_overrides(dotted: Mapping[str, Any]) -> dict[str, Any]:
    """Turn ``{"a.b.c": 1}`` into ``{"a": {"b": {"c": 1}}}`` (the form of ``load_config``).

    Parameters
    ----------
    dotted : Mapping
        Dotted configuration keys and values.

    Returns
    -------
    dict
        The nested overrides.

    Raises
    ------
    DataError
        When a key is both a value and a table.

    Examples
    --------
    >>> nested_overrides({"twin.params.delay_samples": 2, "seed": 1})
    {'twin': {'params': {'delay_samples': 2}}, 'seed': 1}
    """
    out: dict[str, Any] = {}
    for key, val in dotted.items():
        parts = key.split(".")
        node = out
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise DataError(f"sweep key {key!r} goes through {p!r}, which is set to a value")
            node = nxt
        if isinstance(node.get(parts[-1]), dict):
            raise DataError(f"sweep key {key!r} is a table; set its keys instead")
        node[parts[-1]] = val
    return out


def _short(key: str) -> str:
    return key.rsplit(".", 1)[-1]


def _label(values: Mapping[str, Any]) -> str:
    text = "_".join(f"{_short(k)}={v}" for k, v in values.items()) or "base"
    return re.sub(r"[^A-Za-z0-9=.+_-]+", "-", text)[:120]


def _table(obj: Any, where: str) -> dict[str, Any]:
    if obj is None:
        return {}
    if not isinstance(obj, dict):
        raise DataError(f"{where} must be a table of dotted keys")
    return dict(obj)


def sweep_from_dict(data: Mapping[str, Any], *, root: Path | None = None) -> SweepSpec:
    """Parse and validate a sweep from its TOML data.

    Parameters
    ----------
    data : Mapping
        The parsed TOML (a ``sweep`` table).
    root : Path, optional
        Folder against which ``sweep.config`` is resolved.

    Returns
    -------
    SweepSpec
        The sweep with every variant's configuration checked.

    Raises
    ------
    DataError
        For a missing ``[sweep]`` table, a malformed axis or variant, duplicate names, or a
        variant whose configuration does not load (the message names the variant).
    """
    sw = data.get("sweep")
    if not isinstance(sw, dict):
        raise DataError("a sweep file needs a [sweep] table (see inferctl.pipeline.sweep_spec)")
    known = {"name", "config", "base", "axis", "variant", "seeds"}
    if unknown := set(sw) - known:
        raise DataError(f"unknown keys in [sweep]: {sorted(unknown)}; known: {sorted(known)}")
    cfg_path = None if sw.get("config") is None else (root or Path()) / str(sw["config"])
    base = _table(sw.get("base"), "sweep.base")
    axes: list[tuple[str, list[Any]]] = []
    for i, ax in enumerate(sw.get("axis", [])):
        if not isinstance(ax, dict) or set(ax) != {"key", "values"} or not ax["values"]:
            raise DataError(f"sweep.axis[{i}] needs exactly 'key' and a non-empty 'values' list")
        axes.append((str(ax["key"]), list(ax["values"])))
    if "seeds" in sw:
        axes.append(("seed", list(sw["seeds"])))
    variants: list[Variant] = []
    listed = sw.get("variant", [])
    for i, v in enumerate(listed):
        if not isinstance(v, dict) or "name" not in v:
            raise DataError(f"sweep.variant[{i}] needs a 'name' and a 'set' table")
        vals = _table(v.get("set"), f"sweep.variant[{i}].set")
        variants.append(Variant(re.sub(r"[^A-Za-z0-9=.+_-]+", "-", str(v["name"])), vals,
                                {**base, **vals}))
    if axes:
        for combo in itertools.product(*(vals for _, vals in axes)):
            vals = {k: c for (k, _), c in zip(axes, combo, strict=True)}
            variants.append(Variant(_label(vals), vals, {**base, **vals}))
    if not variants:
        variants.append(Variant("base", {}, dict(base)))
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise DataError(f"sweep variant names must be unique; repeated: {dup}")
    for v in variants:
        try:
            twin_params(load_config(cfg_path, overrides=nested_overrides(v.overrides)))
        except DataError as exc:
            raise DataError(f"sweep variant {v.name!r}: {exc}") from exc
    keys = list(dict.fromkeys(k for v in variants for k in v.values))
    return SweepSpec(str(sw.get("name", "sweep")), cfg_path, tuple(variants), tuple(keys))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep TOML file (module docstring for the format).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    SweepSpec
        The validated sweep.

    Raises
    ------
    DataError
        For a missing or invalid file or sweep.
    """
    p = Path(path)
    if not p.is_file():
        raise DataError(f"sweep file {str(p)!r} does not exist")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DataError(f"sweep file {str(p)!r} is not valid TOML: {exc}") from exc
    return sweep_from_dict(data, root=p.parent)
