"""List the leaves in which two ``results.json`` files differ (issue 19: before/after a refactor).

Usage: ``python -m tests.helpers.results_diff BEFORE.json AFTER.json`` (or the two output
folders).  Numbers are compared exactly (``NaN`` equals ``NaN``; ``--rtol`` for a tolerance);
leaves present on one side only count as differences.  Ignored, because they differ from run to
run or describe the build rather than the method:

* ``run`` (run id, timings, machine, cache hits, exported files) and ``stages[*].key`` (cache
  keys contain the source digest);
* wall times: every leaf under a key ``timings_s``, ``stage_timings_s``, ``time_s`` or
  ``total_s`` (seconds measured on a shared machine);
* ``stages[*].version`` where the old value is the new one with a ``+plant.<digest>`` or
  ``+given.<digest>`` suffix (the plant's digest moved from the version into the key);
* ``config.plant.data_dir`` (a path).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["differing_leaves", "main"]

#: Keys whose values are wall times (s).
_SECONDS = frozenset({"timings_s", "stage_timings_s", "time_s", "total_s"})


def _load(p: str) -> Any:
    path = Path(p)
    if path.is_dir():
        path = path / "results.json"
    return json.loads(path.read_text(encoding="utf-8"))


def _ignored(path: tuple[Any, ...], a: Any, b: Any) -> bool:
    if not path:
        return False
    if path[0] == "run" or path[:3] == ("config", "plant", "data_dir"):
        return True
    if any(p in _SECONDS for p in path if isinstance(p, str)):
        return True
    if path[0] == "stages" and len(path) == 3:
        if path[2] == "key":
            return True
        if path[2] == "version" and isinstance(a, str) and isinstance(b, str):
            return a == b or a.startswith((f"{b}+plant.", f"{b}+given."))
    return False


def _equal(a: Any, b: Any, rtol: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) and math.isnan(b):
            return True
        return a == b or (rtol > 0 and math.isclose(a, b, rel_tol=rtol, abs_tol=0.0))
    return bool(a == b)


def differing_leaves(a: Any, b: Any, *, rtol: float = 0.0,
                     path: tuple[Any, ...] = ()) -> Iterator[tuple[tuple[Any, ...], Any, Any]]:
    """Yield ``(path, before, after)`` for every leaf that differs (``"<missing>"`` if absent).

    Parameters
    ----------
    a, b : object
        The two parsed ``results.json`` documents (or sub-trees).
    rtol : float
        Relative tolerance for numbers (0: exact).
    path : tuple
        Path of ``a`` and ``b`` in the documents.

    Yields
    ------
    tuple
        Path, value before, value after.
    """
    if _ignored(path, a, b):
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                if not _ignored((*path, k), a.get(k), b.get(k)):
                    yield (*path, k), a.get(k, "<missing>"), b.get(k, "<missing>")
                continue
            yield from differing_leaves(a[k], b[k], rtol=rtol, path=(*path, k))
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield (*path, "len"), len(a), len(b)
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            yield from differing_leaves(x, y, rtol=rtol, path=(*path, i))
    elif not _equal(a, b, rtol):
        yield path, a, b


def main(argv: list[str] | None = None) -> int:
    """Print the differing leaves of two results files; return 1 if any differ.

    Parameters
    ----------
    argv : list of str, optional
        ``[BEFORE, AFTER]`` and optionally ``--rtol X``.

    Returns
    -------
    int
        0 when no leaf differs.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    rtol = 0.0
    if "--rtol" in args:
        i = args.index("--rtol")
        rtol = float(args[i + 1])
        del args[i:i + 2]
    before, after = _load(args[0]), _load(args[1])
    n_leaves = sum(1 for _ in _leaves(before))
    diffs = list(differing_leaves(before, after, rtol=rtol))
    for p, x, y in diffs[:200]:
        print("/".join(map(str, p)), ":", str(x)[:80], "->", str(y)[:80])
    print(f"{len(diffs)} differing leaves of {n_leaves}")
    return 1 if diffs else 0


def _leaves(a: Any) -> Iterator[Any]:
    if isinstance(a, dict):
        for v in a.values():
            yield from _leaves(v)
    elif isinstance(a, list):
        for v in a:
            yield from _leaves(v)
    else:
        yield a


if __name__ == "__main__":
    raise SystemExit(main())
