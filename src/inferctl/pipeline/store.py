"""Atomic result files and the on-disk stage cache.

Every file is written to a temporary file in the target folder and moved into place with
:func:`os.replace`, so a crash never leaves a half-written result.  Stage results are cached
under ``<out>/cache`` keyed by a hash of the stage name, its code version, the configuration
it depends on and the keys of the stages it consumes: changing a weight recomputes only the
stages downstream of the weights.
"""

from __future__ import annotations

import copyreg
import hashlib
import io
import json
import os
import pickle
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import control
import numpy as np

T = TypeVar("T")


def _rebuild_ss(
    A: Any, B: Any, C: Any, D: Any, dt: Any, inputs: list[str], outputs: list[str], states: list[str]
) -> control.StateSpace:
    return control.ss(A, B, C, D, dt, inputs=inputs, outputs=outputs, states=states)


def _reduce_ss(sys: control.StateSpace) -> tuple[Any, tuple[Any, ...]]:
    """Pickle a python-control ``StateSpace`` by its matrices (its I/O closures do not pickle)."""
    return _rebuild_ss, (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D),
                         sys.dt, list(sys.input_labels), list(sys.output_labels),
                         list(sys.state_labels))


class _Pickler(pickle.Pickler):
    """Pickler that knows python-control state-space systems (local dispatch table, no global change)."""

    dispatch_table = copyreg.dispatch_table.copy()
    dispatch_table[control.StateSpace] = _reduce_ss


def dumps(obj: Any) -> bytes:
    """Pickle ``obj`` (python-control systems included)."""
    buf = io.BytesIO()
    _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        Path(tmp).replace(p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write text (UTF-8) atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _json_default(obj: Any) -> Any:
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


def atomic_write_json(path: str | Path, obj: Any) -> None:
    """Write JSON atomically; numpy arrays become lists, NaN/inf become ``null``."""
    text = json.dumps(json.loads(json.dumps(obj, default=_json_default)), indent=1)
    text = json.dumps(_finite(json.loads(text)), indent=1, allow_nan=False)
    atomic_write_text(path, text + "\n")


def stable_hash(obj: Any) -> str:
    """Hash of a JSON-serializable object (sorted keys), 16 hex digits."""
    text = json.dumps(obj, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def source_digest() -> str:
    """Digest of the package's source files: any code change invalidates every cached stage.

    Configuration changes invalidate only the stages that depend on them (their keys); code
    changes must invalidate everything, or a fixed algorithm would be served stale results.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@dataclass
class StageCache:
    """Pickle cache of stage results under ``root``; ``hits``/``misses`` record what ran.

    ``enabled=False`` turns it into a pass-through (every stage recomputes).  ``code_digest``
    (e.g. :func:`source_digest`) enters every key.
    """

    root: Path
    enabled: bool = True
    code_digest: str = ""
    hits: list[str] = field(default_factory=list)
    misses: list[str] = field(default_factory=list)

    def run(
        self, name: str, version: str, inputs: Any, compute: Callable[[], T]
    ) -> tuple[T, str]:
        """Return ``(result, key)`` for a stage, computing it only if not cached.

        Parameters
        ----------
        name : str
            Stage name.
        version : str
            Code version of the stage; bump it when the stage's algorithm changes.
        inputs : JSON-serializable
            Everything the stage depends on: its configuration and the keys of upstream stages.
        compute : callable
            Computes the result.
        """
        key = f"{name}-{stable_hash({'v': version, 'code': self.code_digest, 'in': inputs})}"
        path = self.root / f"{key}.pkl"
        if self.enabled and path.is_file():
            try:
                with path.open("rb") as fh:
                    result = pickle.load(fh)
            except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
                path.unlink(missing_ok=True)
            else:
                self.hits.append(name)
                return result, key
        result = compute()
        self.misses.append(name)
        if self.enabled:
            atomic_write_bytes(path, dumps(result))
        return result, key
