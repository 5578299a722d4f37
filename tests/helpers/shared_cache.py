"""One stage cache for every pipeline run of a test session (all xdist workers).

Six test modules run the same short configuration of the main job (or its first stages up to
``validation``); a stage's cache key depends only on the configuration sections it declares
and the keys of the stages above it (``pipeline/graph.py``), so runs that share a prefix of the
graph share those cache entries.  :func:`shared_out` gives a fresh output folder whose
``cache`` is a link to one folder under the session's base temporary directory, and holds an
exclusive lock (``fcntl.flock``) while the run uses it: the first module computes, the others
load.  The cache entries are the pipeline's own atomic pickles, so a result read from them is
the result the run would have computed (the cache key includes the package source digest).
What a test asserts on is unchanged: its own output folder, its own ``results.json``.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

__all__ = ["shared_cache_dir", "shared_out"]


def shared_cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The session's shared cache folder (the same for every xdist worker)."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # basetemp is <session root>/popen-gwN under xdist
    d = root / "inferctl-shared-cache"
    d.mkdir(exist_ok=True)
    return d


@contextmanager
def shared_out(tmp_path_factory: pytest.TempPathFactory, name: str, *,
               path: Path | None = None) -> Iterator[Path]:
    """A new output folder (``name`` under the base temp, or ``path``) whose cache is the shared one.

    The shared cache is locked while the folder is in use (the ``with`` block).
    """
    out = tmp_path_factory.mktemp(name) if path is None else path
    out.mkdir(parents=True, exist_ok=True)
    cache = shared_cache_dir(tmp_path_factory)
    (out / "cache").symlink_to(cache, target_is_directory=True)
    with (cache.parent / "inferctl-shared-cache.lock").open("w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield out
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
