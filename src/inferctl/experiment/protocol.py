"""The ``Plant`` and ``Record`` interfaces, and a plant that serves recorded data.

A closed-loop experiment (thesis Sec. 2.2.3, Fig. 3.9) applies references
``r_z``, ``r_y``, ``r_u`` to the inferential loop ``u = K1 r_z + K2 (r_y - y) + r_u``
and records ``u``, ``y``, ``z``.  Any object with the attributes of :class:`Record`
is a record (the digital twin's ``ClosedLoopRecord`` is one); any object with the
methods of :class:`Plant` is a plant: the twin, a user's hardware driver, or the
:class:`RecordedPlant` of this module, which serves records loaded from files
(``.npz`` with keys ``ts_s, r_z, r_y, r_u, u, y, z``, or CSV with a header line
``t_s,r_z,r_y,r_u,u,y,z``).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import os
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_positive_float
from inferctl.errors import DataError
from inferctl.experiment.truth import Truth

__all__ = [
    "SIGNALS",
    "Plant",
    "Record",
    "RecordedPlant",
    "SignalRecord",
    "check_ts",
    "load_record",
    "save_record",
    "validate_record",
]

SIGNALS: tuple[str, ...] = ("r_z", "r_y", "r_u", "u", "y", "z")
"""Names of the recorded signals, in file order."""


@runtime_checkable
class Record(Protocol):
    """Closed-loop record: sampling time and six equally long 1-D float signals (read-only).

    Attributes
    ----------
    ts_s : float
        Sampling time (s).
    r_z, r_y, r_u : ndarray
        References of ``z`` and ``y`` (m) and the input excitation (A).
    u, y, z : ndarray
        Plant input (A), measured and performance outputs (m).
    """

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        ...

    @property
    def r_z(self) -> NDArray[np.float64]:
        """Reference of z (m)."""
        ...

    @property
    def r_y(self) -> NDArray[np.float64]:
        """Reference / noise input at y (m)."""
        ...

    @property
    def r_u(self) -> NDArray[np.float64]:
        """Input disturbance / excitation (A)."""
        ...

    @property
    def u(self) -> NDArray[np.float64]:
        """Plant input (A)."""
        ...

    @property
    def y(self) -> NDArray[np.float64]:
        """Measured output (m)."""
        ...

    @property
    def z(self) -> NDArray[np.float64]:
        """Performance output (m)."""
        ...


@runtime_checkable
class Plant(Protocol):
    """A system that runs closed-loop experiments (the twin, hardware, or recorded data).

    Attributes
    ----------
    ts_s : float
        Sampling time (s).
    truth : Truth or None
        The plant's known dynamics (:class:`~inferctl.experiment.truth.Truth`: exact FRF,
        linear model, runs of any controller), or ``None`` when they are unknown (recorded
        data, hardware).

    Methods
    -------
    run_closed_loop(controller, r_z, r_y, r_u, *, seed)
        Run the loop with the given references and return its :class:`Record`.
    """

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        ...

    @property
    def truth(self) -> Truth | None:
        """The known dynamics, or ``None`` (recorded data, hardware)."""
        ...

    def run_closed_loop(
        self,
        controller: Any,
        r_z: NDArray[np.float64],
        r_y: NDArray[np.float64],
        r_u: NDArray[np.float64],
        *,
        seed: int,
    ) -> Record:
        """Run the loop with ``controller`` and references ``r_z, r_y, r_u``; return the record."""
        ...


@dataclass(frozen=True, eq=False)
class SignalRecord:
    """A validated closed-loop record (implements :class:`Record`).

    Parameters
    ----------
    ts_s : float
        Sampling time in s.
    r_z, r_y, r_u, u, y, z : array_like, shape (n,)
        The signals, finite, all of the same length.
    """

    ts_s: float
    r_z: NDArray[np.float64]
    r_y: NDArray[np.float64]
    r_u: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]

    def __post_init__(self) -> None:
        clean = validate_record(self)
        object.__setattr__(self, "ts_s", clean.ts_s)
        for name in SIGNALS:
            object.__setattr__(self, name, getattr(clean, name))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.u.shape[0])

    @classmethod
    def from_mapping(cls, data: Mapping[str, ArrayLike], *, source: str = "record") -> SignalRecord:
        """Build from a mapping with keys ``ts_s`` and the six signal names."""
        missing = [k for k in ("ts_s", *SIGNALS) if k not in data]
        if missing:
            raise DataError(
                f"{source} lacks {missing}; a record needs ts_s and signals {list(SIGNALS)}, "
                f"found {sorted(data)}"
            )
        try:
            ts = np.asarray(data["ts_s"], dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise DataError(f"{source}: ts_s must be a number (the sampling time in s), got "
                            f"{np.asarray(data['ts_s']).dtype} data ({exc})") from exc
        if ts.size != 1:
            raise DataError(f"{source}: ts_s must be a scalar, got shape {ts.shape}")
        return cls(float(ts[0]), *(np.asarray(data[k]) for k in SIGNALS))


def validate_record(record: Any, *, name: str = "record") -> SignalRecord:
    """Check a record-like object and return it as read-only float arrays.

    Raises
    ------
    DataError
        Missing attribute, non-1-D or non-real signal, unequal lengths, NaN/inf,
        bad sampling time.  Messages name the signal and the offending values.

    Parameters
    ----------
    record : object
        Object with ``ts_s, r_z, r_y, r_u, u, y, z``.
    name : str
        Name used in error messages.

    Returns
    -------
    SignalRecord
        The record as read-only float arrays.
    """
    missing = [k for k in ("ts_s", *SIGNALS) if not hasattr(record, k)]
    if missing:
        raise DataError(f"{name} lacks attribute(s) {missing}; a record has ts_s and {list(SIGNALS)}")
    ts = as_positive_float(record.ts_s, f"{name}.ts_s")
    arrays: dict[str, NDArray[np.float64]] = {}
    for k in SIGNALS:
        a = np.asarray(getattr(record, k))
        if a.ndim != 1:
            raise DataError(f"{name}.{k} must be 1-D, got shape {a.shape}")
        if np.iscomplexobj(a) or not np.issubdtype(a.dtype, np.number):
            raise DataError(f"{name}.{k} must be real numbers, got dtype {a.dtype}")
        a = np.array(a, dtype=float, copy=True)
        bad = ~np.isfinite(a)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise DataError(
                f"{name}.{k} contains {int(bad.sum())} NaN/inf sample(s) (first at index {i}, "
                f"t = {i * ts:g} s); remove or interpolate them"
            )
        a.setflags(write=False)
        arrays[k] = a
    lengths = {k: v.shape[0] for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise DataError(f"{name} signals have unequal lengths {lengths}; all must be equal")
    rec = object.__new__(SignalRecord)
    object.__setattr__(rec, "ts_s", ts)
    for k, v in arrays.items():
        object.__setattr__(rec, k, v)
    return rec


def check_ts(ts_a: float, ts_b: float, what_a: str, what_b: str, *, rtol: float = 1e-9) -> None:
    """Raise :class:`DataError` if two sampling times differ by more than ``rtol`` (relative)."""
    if not math.isclose(ts_a, ts_b, rel_tol=rtol):
        raise DataError(
            f"sampling-time mismatch: {what_a} has ts_s = {ts_a:g} s but {what_b} has "
            f"ts_s = {ts_b:g} s; resample or design the signal at the plant's rate"
        )


# ---------------------------------------------------------------------- files
def load_record(path: str | os.PathLike[str]) -> SignalRecord:
    """Load a record from ``.npz`` (keys ``ts_s`` and signals) or ``.csv`` (header, ``t_s`` column).

    The CSV form has a header line ``t_s,r_z,r_y,r_u,u,y,z`` (column order free); the
    sampling time is the uniform step of ``t_s`` (non-uniform time stamps raise).

    Parameters
    ----------
    path : str or PathLike
        ``.npz`` or ``.csv`` file.

    Returns
    -------
    SignalRecord
        The validated record.

    Raises
    ------
    DataError
        For a missing file, an unknown suffix or invalid content.
    """
    p = Path(path)
    if not p.is_file():
        raise DataError(f"record file {p} does not exist")
    suffix = p.suffix.lower()
    if p.stat().st_size == 0:
        raise DataError(f"record file {p} is empty (0 bytes); the experiment was not saved, "
                        "record it again")
    if suffix == ".npz":
        return _load_npz(p)
    if suffix == ".csv":
        return _load_csv(p)
    raise DataError(f"record file {p} must end in .npz or .csv, got {p.suffix!r}")


def _load_npz(p: Path) -> SignalRecord:
    """Read an ``.npz`` record; a truncated or corrupt archive raises :class:`DataError` naming it."""
    try:
        with np.load(p, allow_pickle=False) as data:
            arrays = {}
            for k in data.files:
                try:
                    arrays[k] = data[k]
                except (zipfile.BadZipFile, EOFError, OSError, ValueError, NotImplementedError) as exc:
                    raise DataError(f"record file {p}: channel {k!r} cannot be read "
                                    f"({type(exc).__name__}: {exc}); the file is truncated or "
                                    "corrupt, copy it again from the target") from exc
    except DataError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, NotImplementedError) as exc:
        raise DataError(f"record file {p} is not a readable .npz archive ({type(exc).__name__}: "
                        f"{exc}); the file is truncated or corrupt, copy it again from the "
                        "target") from exc
    return SignalRecord.from_mapping(arrays, source=str(p))


def _load_csv(p: Path) -> SignalRecord:
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            lines = [ln for ln in fh if not ln.lstrip().startswith("#")]
    except UnicodeDecodeError as exc:
        raise DataError(f"record file {p} is not a UTF-8 text CSV ({exc}); the file is corrupt or "
                        "not a record, copy it again from the target") from exc
    if not lines:
        raise DataError(f"{p} is empty")
    header = [h.strip() for h in next(csv.reader([lines[0]]))]
    need = ["t_s", *SIGNALS]
    missing = [k for k in need if k not in header]
    if missing:
        raise DataError(f"{p}: header {header} lacks column(s) {missing}; need {need}")
    try:
        table = np.loadtxt(io.StringIO("".join(lines[1:])), delimiter=",", ndmin=2)
    except ValueError as exc:
        raise DataError(f"{p}: cannot parse numeric rows ({exc})") from exc
    if table.shape[1] != len(header):
        raise DataError(f"{p}: {table.shape[1]} columns per row but {len(header)} header names")
    t = table[:, header.index("t_s")]
    if t.size < 2 or not np.all(np.isfinite(t)):
        raise DataError(f"{p}: t_s column needs at least 2 finite time stamps")
    ts = (t[-1] - t[0]) / (t.size - 1)
    dev = float(np.max(np.abs(np.diff(t) - ts))) if ts > 0 else math.inf
    if not ts > 0 or dev > 1e-6 * ts:
        raise DataError(
            f"{p}: time stamps are not uniform (mean step {ts:g} s, largest deviation {dev:g} s)"
        )
    data: dict[str, ArrayLike] = {k: table[:, header.index(k)] for k in SIGNALS}
    data["ts_s"] = ts
    return SignalRecord.from_mapping(data, source=str(p))


def save_record(path: str | os.PathLike[str], record: Record) -> Path:
    """Write a record atomically to ``.npz`` or ``.csv`` (temporary file, then ``os.replace``).

    Parameters
    ----------
    path : str or PathLike
        Target ``.npz`` or ``.csv`` file.
    record : Record
        The record.

    Returns
    -------
    Path
        The written path.
    """
    rec = validate_record(record)
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".npz", ".csv"):
        raise DataError(f"record file {p} must end in .npz or .csv, got {p.suffix!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            if suffix == ".npz":
                np.savez(fh, ts_s=np.float64(rec.ts_s), **{k: getattr(rec, k) for k in SIGNALS})
            else:
                n = rec.u.shape[0]
                cols = np.column_stack([np.arange(n) * rec.ts_s, *(getattr(rec, k) for k in SIGNALS)])
                buf = io.StringIO()
                np.savetxt(buf, cols, delimiter=",", fmt="%.17g",
                           header=",".join(("t_s", *SIGNALS)), comments="")
                fh.write(buf.getvalue().encode())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)  # noqa: PTH105  (atomic rename, the documented contract)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


# ---------------------------------------------------------------------- recorded plant
class RecordedPlant:
    """A :class:`Plant` that serves previously recorded closed-loop experiments.

    For users with a real setup: run the experiments on the hardware, save each
    record (:func:`save_record`), and pass the files here.  ``run_closed_loop``
    returns the record whose references equal the requested ones (to ``rtol``);
    the controller and seed cannot change recorded data and are ignored (the
    noise is whatever the hardware produced).  When several records share the same
    references (e.g. the "identification" and "new_noise" experiments of Sec. 6.2.2),
    they are served in the order given, each once, before any is served again.

    Parameters
    ----------
    records : mapping of str to Record
        Named records; all must share one sampling time.
    rtol : float
        Relative tolerance of the reference matching.
    checks : mapping, optional
        Results of consistency checks of the records (``{name: RecordCheck}``), kept for the
        report (:func:`inferctl.experiment.plan.load_recorded` fills it).
    """

    def __init__(self, records: Mapping[str, Record], *, rtol: float = 1e-6,
                 checks: Mapping[str, Any] | None = None) -> None:
        if not records:
            raise DataError("RecordedPlant needs at least one record")
        clean = {str(k): validate_record(v, name=f"record {k!r}") for k, v in records.items()}
        first, rec0 = next(iter(clean.items()))
        for k, r in clean.items():
            check_ts(r.ts_s, rec0.ts_s, f"record {k!r}", f"record {first!r}")
        self._records = clean
        self._ts_s = rec0.ts_s
        self._rtol = float(rtol)
        self._served: dict[str, int] = dict.fromkeys(clean, 0)
        self._checks = dict(checks or {})
        h = hashlib.sha256(f"{self._ts_s!r}:{self._rtol!r}".encode())
        for k, r in clean.items():
            h.update(k.encode())
            for name in SIGNALS:
                h.update(np.ascontiguousarray(getattr(r, name)).tobytes())
        self._digest = h.hexdigest()

    @property
    def digest(self) -> str:
        """SHA-256 of the records (names, sampling time, samples): the run's cache key."""
        return self._digest

    @property
    def checks(self) -> dict[str, Any]:
        """Consistency-check results of the records (empty unless given)."""
        return dict(self._checks)

    @classmethod
    def from_files(cls, files: Mapping[str, str | os.PathLike[str]], **kwargs: Any) -> RecordedPlant:
        """Load named records from ``.npz`` / ``.csv`` files: ``{"identification": "id.npz", ...}``."""
        return cls({k: load_record(v) for k, v in files.items()}, **kwargs)

    @property
    def ts_s(self) -> float:
        """Sampling time in s (shared by all records)."""
        return self._ts_s

    @property
    def truth(self) -> None:
        """No truth: the dynamics behind recorded data are unknown."""
        return None

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the stored records."""
        return tuple(self._records)

    def record(self, name: str) -> SignalRecord:
        """Return the record called ``name``."""
        if name not in self._records:
            raise KeyError(f"no record named {name!r}; records are {list(self._records)}")
        return self._records[name]

    def run_closed_loop(
        self,
        controller: Any,
        r_z: ArrayLike,
        r_y: ArrayLike,
        r_u: ArrayLike,
        *,
        seed: int | None = None,
    ) -> SignalRecord:
        """Return the stored record whose ``r_z, r_y, r_u`` match the requested references.

        Raises
        ------
        DataError
            No stored record has these references (the message lists lengths and
            the closest mismatch).
        """
        del controller, seed  # recorded data cannot be re-run
        want = {k: np.asarray(v, dtype=float) for k, v in (("r_z", r_z), ("r_y", r_y), ("r_u", r_u))}
        reasons = []
        matches = []
        for name, rec in self._records.items():
            why = ""
            for k, w in want.items():
                have = getattr(rec, k)
                if have.shape != w.shape:
                    why = f"{k} has {have.shape[0]} samples, requested {w.shape}"
                    break
                scale = max(float(np.max(np.abs(w), initial=0.0)), 1e-300)
                err = float(np.max(np.abs(have - w), initial=0.0))
                if err > self._rtol * scale:
                    why = f"{k} differs by up to {err:.3g} (relative {err / scale:.3g})"
                    break
            if why:
                reasons.append(f"{name!r}: {why}")
            else:
                matches.append(name)
        if matches:
            name = min(matches, key=lambda k: self._served[k])  # first least-served, stable
            self._served[name] += 1
            return self._records[name]
        raise DataError(
            "no recorded experiment matches the requested references; " + "; ".join(reasons)
        )
