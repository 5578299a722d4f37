"""Atomic file writes and JSON conversion, shared by the pipeline's cache and the report's export.

Every file is written to a temporary file in the target folder and moved into place with
:func:`os.replace`, so a crash never leaves a half-written file.  The temporary file is
created with mode 0600 (:func:`tempfile.mkstemp`); before the rename it gets the mode a
plain ``open(path, "w")`` would give, ``0o666 & ~umask`` (0644 with the usual umask 022),
so that a report copied to a shared folder stays readable.

This module sits below every subpackage (it imports only numpy and the standard library).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "current_umask",
    "json_default",
    "to_json_text",
]


def current_umask() -> int:
    """Return the process's file-mode creation mask.

    On Linux it is read from ``/proc/self/status`` (no change of process state); elsewhere
    :func:`os.umask` is set and restored at once.

    Returns
    -------
    int
        The umask, e.g. ``0o022``.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically with the mode ``0o666 & ~umask``.

    Parameters
    ----------
    path : str or Path
        Target file; missing parent folders are created.
    data : bytes
        File content.

    Returns
    -------
    Path
        The written path.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fchmod(fh.fileno(), 0o666 & ~current_umask())
            os.fsync(fh.fileno())
        Path(tmp).replace(p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 text atomically (see :func:`atomic_write_bytes`).

    Parameters
    ----------
    path : str or Path
        Target file.
    text : str
        File content.

    Returns
    -------
    Path
        The written path.
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_default(obj: Any) -> Any:
    """Convert numpy arrays and scalars and complex numbers for :func:`json.dumps`.

    Parameters
    ----------
    obj : object
        An object :mod:`json` cannot serialize by itself.

    Returns
    -------
    object
        A list, a float/int/bool, or ``{"real": ..., "imag": ...}`` for complex data.

    Raises
    ------
    TypeError
        For any other type.
    """
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            return {"real": obj.real.tolist(), "imag": obj.imag.tolist()}
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, complex):
        return {"real": obj.real, "imag": obj.imag}
    raise TypeError(f"cannot serialize {type(obj).__name__} to JSON")


def _finite(obj: Any) -> Any:
    """Replace non-finite floats by None (JSON has no NaN/inf)."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def to_json_text(obj: Any) -> str:
    """Serialize to indented JSON: numpy arrays become lists, NaN/inf become ``null``.

    Parameters
    ----------
    obj : object
        Nested dicts/lists of numbers, strings, numpy arrays and complex numbers.

    Returns
    -------
    str
        The JSON text (no trailing newline).
    """
    plain = json.loads(json.dumps(obj, default=json_default))
    return json.dumps(_finite(plain), indent=1, allow_nan=False)


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write JSON atomically (see :func:`to_json_text` and :func:`atomic_write_bytes`).

    Parameters
    ----------
    path : str or Path
        Target file.
    obj : object
        The data.

    Returns
    -------
    Path
        The written path.
    """
    return atomic_write_text(path, to_json_text(obj) + "\n")
