"""Nested look-ups in parsed ``results.json`` mappings (layer 0: no inferctl imports)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["as_number", "get_path"]


def get_path(d: Mapping[str, Any], *path: str) -> Any:
    """Return ``d[path[0]][path[1]]...``, or ``None`` where a key is missing (a stage did not run).

    Parameters
    ----------
    d : Mapping
        A parsed ``results.json`` (or any nested mapping).
    *path : str
        The keys, outermost first.

    Returns
    -------
    Any
        The value, or ``None``.

    Examples
    --------
    >>> get_path({"a": {"b": 1}}, "a", "b"), get_path({"a": {}}, "a", "b")
    (1, None)
    """
    node: Any = d
    for p in path:
        if not isinstance(node, Mapping) or p not in node:
            return None
        node = node[p]
    return node


def as_number(x: Any) -> float:
    """Return ``x`` as a float if it is a real number (not a bool), else NaN.

    Parameters
    ----------
    x : Any
        A value read from a results mapping.

    Returns
    -------
    float
        The number, or ``nan`` (missing, ``None``, a string, a bool).

    Examples
    --------
    >>> as_number(2), as_number(None) != as_number(None), as_number(True) != as_number(True)
    (2.0, True, True)
    """
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else math.nan
