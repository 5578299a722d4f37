"""The on-disk stage cache.

Cache files are written atomically (:mod:`inferctl._io`).  Stage results are cached
under ``<out>/cache`` keyed by a hash of the stage name, its code version, the configuration
it depends on and the keys of the stages it consumes: changing a weight recomputes only the
stages downstream of the weights.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import pickle
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from inferctl._io import atomic_write_bytes, json_default
from inferctl._pickling import dumps

__all__ = ["StageCache", "prune_cache"]

#: Default size cap of a cache folder: after each run the least recently used entries beyond
#: it are removed (never those the run used).  One default configuration takes about 40 MB.
DEFAULT_CACHE_MAX_MB = 500.0

T = TypeVar("T")


def stable_hash(obj: Any) -> str:
    """Hash of a JSON-serializable object (sorted keys).

    Parameters
    ----------
    obj : object
        JSON-serializable data (numpy arrays allowed).

    Returns
    -------
    str
        16 hex digits of its SHA-256.
    """
    text = json.dumps(obj, sort_keys=True, default=json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def source_digest() -> str:
    """Digest of the package's source files: any code change invalidates every cached stage.

    Configuration changes invalidate only the stages that depend on them (their keys); code
    changes must invalidate everything, or a fixed algorithm would be served stale results.

    Returns
    -------
    str
        16 hex digits.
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

    Parameters
    ----------
    root : Path
        Cache folder.
    enabled : bool
        ``False`` turns the cache into a pass-through (every stage recomputes).
    code_digest : str
        Enters every key (e.g. :func:`source_digest`).

    Attributes
    ----------
    hits, misses : list of str
        Names of the stages served from the cache and of those computed.
    """

    root: Path
    enabled: bool = True
    code_digest: str = ""
    hits: list[str] = field(default_factory=list)
    misses: list[str] = field(default_factory=list)

    def key(self, name: str, version: str, inputs: Any) -> str:
        """Return the cache key of a stage.

        Parameters
        ----------
        name : str
            Stage name.
        version : str
            Code version of the stage; bump it when the stage's algorithm changes.
        inputs : JSON-serializable
            Everything the stage depends on: its configuration and the keys of upstream stages.

        Returns
        -------
        str
            ``"<name>-<16 hex digits>"``.
        """
        return f"{name}-{stable_hash({'v': version, 'code': self.code_digest, 'in': inputs})}"

    def fetch(self, name: str, key: str, compute: Callable[[], T]) -> T:
        """Return the result stored under ``key``, or compute and store it.

        Parameters
        ----------
        name : str
            Stage name (recorded in ``hits`` or ``misses``).
        key : str
            Its key (:meth:`key`).
        compute : callable
            Computes the result.

        Returns
        -------
        object
            The stage result.
        """
        path = self.root / f"{key}.pkl"
        if self.enabled and path.is_file():
            try:
                with path.open("rb") as fh:
                    result: T = pickle.load(fh)
            except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
                path.unlink(missing_ok=True)
            else:
                self.hits.append(name)
                with contextlib.suppress(OSError):
                    os.utime(path)  # least-recently-used order for prune_cache
                return result
        result = compute()
        self.misses.append(name)
        if self.enabled:
            atomic_write_bytes(path, dumps(result))
        return result

    def run(self, name: str, version: str, inputs: Any, compute: Callable[[], T]) -> tuple[T, str]:
        """Return ``(result, key)`` for a stage, computing it only if not cached.

        Parameters
        ----------
        name : str
            Stage name.
        version : str
            Code version of the stage.
        inputs : JSON-serializable
            Its configuration and the keys of upstream stages.
        compute : callable
            Computes the result.

        Returns
        -------
        tuple
            ``(result, key)``.
        """
        key = self.key(name, version, inputs)
        return self.fetch(name, key, compute), key


def cache_size_bytes(root: Path) -> int:
    """Total size of the cache files under ``root``.

    Parameters
    ----------
    root : Path
        Cache folder.

    Returns
    -------
    int
        Bytes (0 if the folder does not exist).
    """
    return sum(p.stat().st_size for p in Path(root).glob("*.pkl")) if Path(root).is_dir() else 0


def prune_cache(root: Path, *, max_bytes: float | None = None, keep: frozenset[str] = frozenset()
                ) -> list[Path]:
    """Remove cache entries: all but ``keep``, or the least recently used beyond ``max_bytes``.

    Parameters
    ----------
    root : Path
        Cache folder.
    max_bytes : float, optional
        Size cap; ``None`` removes every entry not in ``keep``.
    keep : frozenset of str
        Keys (file stems) never removed, e.g. those of the last run.

    Returns
    -------
    list of Path
        The removed files.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    for tmp in root.glob(".*.tmp"):
        tmp.unlink(missing_ok=True)
    entries = sorted(root.glob("*.pkl"), key=lambda p: p.stat().st_mtime)  # oldest first
    removed: list[Path] = []
    total = sum(p.stat().st_size for p in entries)
    for p in entries:
        if p.stem in keep:
            continue
        if max_bytes is not None and total <= max_bytes:
            break
        total -= p.stat().st_size
        p.unlink(missing_ok=True)
        removed.append(p)
    return removed
