"""One input normalizer for the whole package: shapes, dtypes and finiteness, with exact messages."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError, ShapeError

__all__ = ["as_array", "as_positive_float"]


def as_array(
    x: ArrayLike,
    name: str,
    *,
    ndim: int | None = None,
    shape: Sequence[int | None] | None = None,
    dtype: type = float,
    finite: bool = True,
) -> NDArray:
    """Convert ``x`` to a numpy array and validate it.

    Parameters
    ----------
    x : array_like
        Input.
    name : str
        Name used in error messages.
    ndim : int, optional
        Required number of dimensions.
    shape : sequence of int or None, optional
        Required shape; ``None`` entries are free.
    dtype : type
        ``float`` or ``complex``.
    finite : bool
        Reject NaN and inf.

    Raises
    ------
    ShapeError
        Wrong number of dimensions or shape (the message prints both shapes).
    DataError
        NaN or inf (the message prints the first offending index), or a complex
        value where a real one was required.
    """
    arr = np.asarray(x)
    if dtype is float and np.iscomplexobj(arr):
        if np.any(arr.imag != 0):
            raise DataError(f"{name} must be real, got complex values")
        arr = arr.real
    try:
        arr = arr.astype(dtype, copy=False)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name} must be numeric ({dtype.__name__}), got {arr.dtype}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ShapeError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        if arr.ndim != len(shape) or any(
            s is not None and s != a for s, a in zip(shape, arr.shape, strict=False)
        ):
            want = tuple("*" if s is None else s for s in shape)
            raise ShapeError(f"{name} must have shape {want}, got {arr.shape}")
    if finite and arr.size and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise DataError(
            f"{name} contains NaN or inf (first at index {tuple(int(i) for i in bad)}); "
            "remove or interpolate the bad samples before calling"
        )
    return arr


def as_positive_float(x: float, name: str, *, allow_zero: bool = False) -> float:
    """Validate a finite positive scalar (or non-negative with ``allow_zero``)."""
    try:
        v = float(x)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name} must be a number, got {x!r}") from exc
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        cond = ">= 0" if allow_zero else "> 0"
        raise DataError(f"{name} must be finite and {cond}, got {x!r}")
    return v
