"""Records with ``m`` inputs and ``p`` outputs, named per channel, and the MIMO plant interface.

A MIMO closed-loop experiment applies ``r_z`` (q columns), ``r_y`` (p) and ``r_u`` (m) to the
loop ``u = K [r_z; r_y - y] + r_u`` (or ``u = K (r_y - y) + r_u``) and records ``u`` (m, A),
``y`` (p, m) and ``z`` (q, m or rad).  Every column has a name (the actuator or sensor it
is: ``a1``, ``s3``, ...), so a file says which channel is which and the checks
(:mod:`inferctl.experiment.mimo_records_check`) can name a swapped or scaled one.

File format (``.npz``, written atomically): ``ts_s``, the three name arrays
``input_names``, ``output_names``, ``performance_names`` (unicode), and the six signals
``r_z, r_y, r_u, u, y, z`` as 2-D arrays ``(n_samples, n_channels)``, plus ``layout =
"mimo-1"``.  A SISO record (:func:`~inferctl.experiment.protocol.save_record`, 1-D signals)
is unchanged and is also read by :func:`load_mimo_record` as one channel each (names
``u``, ``y``, ``z``).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from inferctl._checks import as_positive_float
from inferctl._io import atomic_write_bytes
from inferctl.errors import DataError
from inferctl.experiment.protocol import load_record

__all__ = ["LAYOUT", "MimoPlant", "MimoSignalRecord", "load_mimo_record", "save_mimo_record",
           "validate_mimo_record"]

LAYOUT = "mimo-1"
"""Value of the ``layout`` key of a MIMO record file."""

_GROUPS = (("r_z", "performance_names"), ("r_y", "output_names"), ("r_u", "input_names"),
           ("u", "input_names"), ("y", "output_names"), ("z", "performance_names"))


@runtime_checkable
class MimoPlant(Protocol):
    """A plant with named inputs and outputs that runs MIMO closed-loop experiments.

    The twin through a channel selection
    (:class:`~inferctl.plant.twin_channels.ChannelTwin`) is one.

    Attributes
    ----------
    ts_s : float
        Sampling time (s).
    input_names, output_names, performance_names : tuple of str
        Channel names.
    """

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        ...

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs."""
        ...

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the measured outputs."""
        ...

    @property
    def performance_names(self) -> tuple[str, ...]:
        """Names of the performance variables."""
        ...

    def run_closed_loop(self, controller: Any, r_z: Any = None, r_y: Any = None,
                        r_u: Any = None, *, seed: int) -> Any:
        """Run the loop; return a record with the attributes of :class:`MimoSignalRecord`."""
        ...


@dataclass(frozen=True, eq=False)
class MimoSignalRecord:
    """A validated MIMO record (build it with :func:`validate_mimo_record`).

    Attributes
    ----------
    ts_s : float
        Sampling time (s).
    input_names, output_names, performance_names : tuple of str
        Names of the ``m`` inputs, ``p`` measured outputs, ``q`` performance variables.
    r_z, r_y, r_u, u, y, z : ndarray, shape (n, q), (n, p), (n, m), (n, m), (n, p), (n, q)
        The signals, read-only.
    """

    ts_s: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    performance_names: tuple[str, ...]
    r_z: NDArray[np.float64]
    r_y: NDArray[np.float64]
    r_u: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.u.shape[0])


def _names(record: Any, attr: str, name: str) -> tuple[str, ...]:
    v = getattr(record, attr, None)
    if v is None:
        raise DataError(f"{name} lacks {attr}; a MIMO record names every channel")
    names = tuple(str(s) for s in np.asarray(v).reshape(-1))
    if not names or len(set(names)) != len(names) or any(not s for s in names):
        raise DataError(f"{name}.{attr} must be distinct non-empty names, got {list(names)}")
    return names


def validate_mimo_record(record: Any, *, name: str = "record") -> MimoSignalRecord:
    """Check a MIMO record-like object and return it as read-only 2-D float arrays.

    Parameters
    ----------
    record : object
        With ``ts_s``, the three name tuples and the six signals (1-D signals are one column).
    name : str
        Name used in messages.

    Returns
    -------
    MimoSignalRecord
        The checked record.

    Raises
    ------
    DataError
        Missing attribute, names not matching the columns, unequal lengths, NaN/inf (naming the
        channel and the first bad sample).
    """
    if not hasattr(record, "ts_s"):
        raise DataError(f"{name} lacks ts_s (the sampling time in s)")
    ts = as_positive_float(record.ts_s, f"{name}.ts_s")
    names = {a: _names(record, a, name) for a in ("input_names", "output_names",
                                                  "performance_names")}
    dup = {n for g in names.values() for n in g}
    if len(dup) != sum(len(g) for g in names.values()):
        raise DataError(f"{name}: a channel name appears twice among inputs, outputs and "
                        f"performance variables: {names}")
    arrays: dict[str, NDArray[np.float64]] = {}
    for sig, attr in _GROUPS:
        if not hasattr(record, sig):
            raise DataError(f"{name} lacks signal {sig!r}")
        a = np.asarray(getattr(record, sig))
        if a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or np.iscomplexobj(a) or not np.issubdtype(a.dtype, np.number):
            raise DataError(f"{name}.{sig} must be a real 2-D array (n_samples, n_channels), got "
                            f"{a.dtype} shape {a.shape}")
        if a.shape[1] != len(names[attr]):
            raise DataError(f"{name}.{sig} has {a.shape[1]} column(s) but {attr} names "
                            f"{len(names[attr])}: {list(names[attr])}")
        a = np.array(a, dtype=float, copy=True)
        bad = ~np.isfinite(a)
        if np.any(bad):
            k, c = np.argwhere(bad)[0]
            raise DataError(f"{name}.{sig} channel {names[attr][c]!r} contains NaN/inf (first at "
                            f"sample {k}, t = {k * ts:g} s)")
        a.setflags(write=False)
        arrays[sig] = a
    lengths = {k: v.shape[0] for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise DataError(f"{name} signals have unequal lengths {lengths}")
    return MimoSignalRecord(ts, names["input_names"], names["output_names"],
                            names["performance_names"], *(arrays[s] for s, _ in _GROUPS))


def save_mimo_record(path: str | os.PathLike[str], record: Any) -> Path:
    """Write a MIMO record atomically to ``.npz`` (the layout of the module docstring).

    The archive is built in memory and written by :func:`inferctl._io.atomic_write_bytes`
    (temporary file, ``os.replace``; mode ``0o666 & ~umask``).

    Parameters
    ----------
    path : str or PathLike
        Target ``.npz`` file.
    record : object
        A MIMO record (see :func:`validate_mimo_record`).

    Returns
    -------
    Path
        The written file.
    """
    rec = validate_mimo_record(record)
    p = Path(path)
    if p.suffix.lower() != ".npz":
        raise DataError(f"a MIMO record file must end in .npz, got {p.suffix!r}")
    buf = io.BytesIO()
    np.savez(buf, layout=np.str_(LAYOUT), ts_s=np.float64(rec.ts_s),
             input_names=np.array(rec.input_names), output_names=np.array(rec.output_names),
             performance_names=np.array(rec.performance_names),
             **{s: getattr(rec, s) for s, _ in _GROUPS})
    return atomic_write_bytes(p, buf.getvalue())


def load_mimo_record(path: str | os.PathLike[str]) -> MimoSignalRecord:
    """Load a MIMO record (``.npz``), or a SISO record as one channel per signal.

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    MimoSignalRecord
        The checked record.

    Raises
    ------
    DataError
        Missing or unreadable file, an unknown layout, invalid content.
    """
    p = Path(path)
    if not p.is_file():
        raise DataError(f"record file {p} does not exist")
    if p.suffix.lower() == ".npz":
        try:
            with np.load(p, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError) as exc:
            raise DataError(f"record file {p} is not a readable .npz archive ({exc})") from exc
        if "layout" in arrays:
            if str(arrays["layout"]) != LAYOUT:
                raise DataError(f"record file {p} has layout {str(arrays['layout'])!r}; this "
                                f"version reads {LAYOUT!r}")
            rec = _Loaded(float(np.asarray(arrays["ts_s"]).reshape(-1)[0]), arrays)
            return validate_mimo_record(rec, name=str(p))
    siso = load_record(p)
    one = _Loaded(siso.ts_s, {"input_names": np.array(["u"]), "output_names": np.array(["y"]),
                              "performance_names": np.array(["z"]),
                              **{s: getattr(siso, s) for s, _ in _GROUPS}})
    return validate_mimo_record(one, name=str(p))


class _Loaded:
    """Attribute view of a loaded mapping (for :func:`validate_mimo_record`)."""

    def __init__(self, ts_s: float, arrays: dict[str, Any]) -> None:
        self.ts_s = ts_s
        for k, v in arrays.items():
            if k not in ("ts_s", "layout"):
                setattr(self, k, v)
