"""The output folder as one unit: writability check, lock, staging, commit, recovery, manifest.

A run writes ``report.html``, ``results.json``, ``controllers/`` and ``manifest.json`` into a
staging folder ``OUT/.staging-<run id>`` and then commits them: a journal ``OUT/.commit``
naming the run is written (atomically), each entry of the folder is swapped for the new one
(the old one moved to ``OUT/.old-<run id>``), then the journal and the old entries are removed.
A failure inside the swap is rolled back at once; a kill during it is rolled forward by the
next run (the journal says the staging folder is complete).  So the folder always holds one
run's complete output, and ``manifest.json`` (run id, SHA-256 of every file) lets a reader
check it (:func:`verify_output`).  The report and ``results.json`` carry the same run id.

A lock file ``OUT/.lock`` (``fcntl.flock``, released by the kernel when the process dies) holds
the pid of the run that owns the folder; a second run stops with a message naming it.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from inferctl._io import atomic_write_text
from inferctl.errors import InferctlError

try:  # POSIX only; on other systems the lock is advisory-free (pid file only)
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = ["OutputError", "verify_output"]

#: The entries of a run's output, in commit order (the manifest last marks completeness).
ENTRIES = ("controllers", "results.json", "report.html", "manifest.json")
_JOURNAL = ".commit"
_LOCK = ".lock"


class OutputError(InferctlError, OSError):
    """The output folder cannot be used (not a folder, not writable, locked by another run)."""


def prepare_output_dir(out: Path) -> Path:
    """Create ``out`` if needed and check that it is a writable folder, before any computing.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    Path
        The folder, resolved.

    Raises
    ------
    OutputError
        If ``out`` (or a parent) is a file, or the folder cannot be created or written.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {str(out)!r} is a file, not a folder; fix: name a folder "
                          "(it is created if missing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".probe-", suffix=".tmp")
        os.close(fd)
        Path(probe).unlink()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        if exc.errno == errno.ENOTDIR or isinstance(exc, FileExistsError):
            reason = "a parent of it is a file"
        raise OutputError(f"--out {str(out)!r} is not a writable folder ({reason}); fix: choose a "
                          "folder you can write to") from exc
    return out.resolve()


@contextlib.contextmanager
def output_lock(out: Path) -> Iterator[None]:
    """Hold the lock of an output folder for the duration of a run.

    Parameters
    ----------
    out : Path
        Output folder (exists).

    Yields
    ------
    None
        While locked.

    Raises
    ------
    OutputError
        If another process holds the lock; the message names its pid.
    """
    path = Path(out) / _LOCK
    fh = path.open("a+", encoding="utf-8")
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                fh.seek(0)
                pid = fh.read().strip() or "unknown"
                raise OutputError(f"output folder {str(out)!r} is in use by another inferctl run "
                                  f"(pid {pid}); fix: wait for it to finish or use another --out") from exc
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        yield
    finally:
        fh.close()


def _rmtree(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    else:
        p.unlink(missing_ok=True)


def _move(src: Path, dst: Path) -> None:
    src.replace(dst)


def recover_output(out: Path) -> str | None:
    """Finish a commit that a kill interrupted (roll forward), if a journal is present.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    str or None
        The run id rolled forward, or ``None`` if there was nothing to do.
    """
    journal = out / _JOURNAL
    if not journal.is_file():
        return None
    try:
        run_id = json.loads(journal.read_text(encoding="utf-8"))["run_id"]
    except (OSError, ValueError, KeyError, TypeError):
        journal.unlink(missing_ok=True)
        return None
    staging, old = out / f".staging-{run_id}", out / f".old-{run_id}"
    if staging.is_dir():
        old.mkdir(exist_ok=True)
        for name in ENTRIES:
            src = staging / name
            if src.exists():  # not yet moved: what is in place is the previous run's
                if (out / name).exists():
                    _rmtree(old / name)
                    _move(out / name, old / name)
                _move(src, out / name)
    journal.unlink(missing_ok=True)
    _rmtree(old)
    _rmtree(staging)
    return str(run_id)


def remove_orphans(out: Path) -> list[Path]:
    """Remove temporaries of killed runs: staging/old folders and ``.*.tmp`` files.

    Call it with the lock held and after :func:`recover_output`.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    list of Path
        What was removed.
    """
    removed: list[Path] = []
    for p in out.iterdir():
        if p.name.startswith((".staging-", ".old-")):
            _rmtree(p)
            removed.append(p)
    for folder in (out, out / "cache", out / "controllers"):
        if folder.is_dir():
            for p in folder.glob(".*.tmp"):
                p.unlink(missing_ok=True)
                removed.append(p)
    return removed


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.name != "manifest.json")


def _finite(x: Any) -> Any:
    """``None`` for a non-finite float (strict JSON), the value otherwise."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _controller_index(folder: Path) -> dict[str, Any]:
    """``{file stem: {status, recommended, warning}}`` from the exported JSON files."""
    index: dict[str, Any] = {}
    for p in sorted((folder / "controllers").glob("*.json")):
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(d, dict) and "status" in d:
            index[p.stem] = {"status": d["status"], "recommended": d.get("recommended", False),
                             "warning": d.get("warning")}
    return index


def write_manifest(folder: Path, run_id: str, *, recommended: dict[str, Any] | None = None) -> Path:
    """Write ``manifest.json``: the run id, the SHA-256 of every file, the controllers' status.

    Parameters
    ----------
    folder : Path
        The (staging) folder holding the run's output.
    run_id : str
        The run's id.
    recommended : dict, optional
        The recommended controller (``results["summary"]["recommended"]``): its name, file,
        reason and guarantee go into the manifest.

    Returns
    -------
    Path
        The manifest: ``run_id``, ``sha256``, and ``recommended`` and ``controllers`` (status
        per exported file, read from the files) when there are any.
    """
    files = {str(p.relative_to(folder)): _digest(p) for p in _files(folder)}
    man: dict[str, Any] = {"run_id": run_id, "sha256": files}
    if recommended:
        man["recommended"] = {k: _finite(recommended.get(k)) for k in
                              ("name", "export_file", "reason", "caveat", "J_wc_P9", "performance",
                               "performance_label")}
    index = _controller_index(folder)
    if index:
        man["controllers"] = index
    return atomic_write_text(folder / "manifest.json", json.dumps(man, indent=1) + "\n")


def verify_output(out: Path) -> str:
    """Check that an output folder holds one run's complete output.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    str
        The run id.

    Raises
    ------
    OutputError
        If the manifest is missing, a file is missing, extra or changed, or the run ids of
        ``results.json`` and ``report.html`` differ from the manifest's.
    """
    try:
        man = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
        run_id, files = str(man["run_id"]), dict(man["sha256"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise OutputError(f"{str(out)!r} has no valid manifest.json: not a complete inferctl output") from exc
    present = {str(p.relative_to(out)) for p in out.glob("controllers/**/*") if p.is_file()}
    present |= {n for n in ("results.json", "report.html") if (out / n).is_file()}
    if present != set(files):
        raise OutputError(f"{str(out)!r}: files {sorted(present ^ set(files))} do not match the manifest "
                          f"of run {run_id}")
    for name, digest in files.items():
        if _digest(out / name) != digest:
            raise OutputError(f"{str(out)!r}: {name} differs from the manifest of run {run_id}")
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    if results.get("run", {}).get("run_id") != run_id:
        raise OutputError(f"{str(out)!r}: results.json is not from run {run_id}")
    if f"run {run_id}" not in (out / "report.html").read_text(encoding="utf-8"):
        raise OutputError(f"{str(out)!r}: report.html is not from run {run_id}")
    return run_id


def _rollback(out: Path, old: Path, staging: Path, swapped: list[str]) -> None:
    for name in reversed(swapped):
        if (out / name).exists():
            _move(out / name, staging / name)
        if (old / name).exists():
            _move(old / name, out / name)


def commit_output(out: Path, staging: Path, run_id: str) -> None:
    """Swap the staged output into ``out`` as one unit (see the module docstring).

    Parameters
    ----------
    out : Path
        Output folder.
    staging : Path
        ``out/.staging-<run_id>`` with every entry of :data:`ENTRIES`.
    run_id : str
        The run's id.
    """
    old = out / f".old-{run_id}"
    old.mkdir(exist_ok=True)
    atomic_write_text(out / _JOURNAL, json.dumps({"run_id": run_id}) + "\n")
    swapped: list[str] = []
    try:
        for name in ENTRIES:
            if (out / name).exists():
                _move(out / name, old / name)
            swapped.append(name)
            if (staging / name).exists():
                _move(staging / name, out / name)
    except BaseException:
        _rollback(out, old, staging, swapped)
        (out / _JOURNAL).unlink(missing_ok=True)
        raise
    (out / _JOURNAL).unlink(missing_ok=True)
    _rmtree(old)
    _rmtree(staging)


def staging_dir(out: Path, run_id: str) -> Path:
    """Create and return the staging folder of a run.

    Parameters
    ----------
    out : Path
        Output folder.
    run_id : str
        The run's id.

    Returns
    -------
    Path
        ``out/.staging-<run_id>`` (empty).
    """
    p = out / f".staging-{run_id}"
    _rmtree(p)
    p.mkdir()
    return p


def read_json(path: Path) -> Any:
    """Read a JSON file (helper of the tests and of ``cache prune``).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    object
        Its content.
    """
    return json.loads(Path(path).read_text(encoding="utf-8"))
