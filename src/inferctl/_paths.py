"""Nested look-ups in parsed ``results.json`` mappings (layer 0: no inferctl imports)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["get_path"]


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
