"""Frequency-response data as a first-class type.

One layout everywhere: ``data[k, i, j]`` is the response from input ``j`` to
output ``i`` at frequency ``omega_rad_s[k]`` (frequency first, rad/s inside).
Use :meth:`FrequencyResponse.from_hz` / :attr:`FrequencyResponse.freqs_hz` at
user-facing surfaces.

The optional per-frequency covariance ``covariance[k]`` is the covariance matrix
of ``data[k].reshape(-1)`` (C order: index ``i * n_in + j``), i.e. of the
vectorized response, as estimated from period-to-period variation (thesis
Sec. 2.2.2, eq. (2.9)-(2.14)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd_algebra import ResponseAlgebra
from inferctl.lti.ssops import eval_points, freqresp_matrices, ss_data
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, timebase_of

__all__ = ["FrequencyResponse", "stack"]

_Index = int | str | slice | Sequence[int | str]


def _default_names(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{k}" for k in range(n))


@dataclass(frozen=True, eq=False)
class FrequencyResponse(ResponseAlgebra):
    """Frequency-response data of a MIMO system on a frequency grid.

    Parameters
    ----------
    omega_rad_s : array_like, shape (n_freq,)
        Strictly increasing, non-negative frequencies in rad/s.
    data : array_like, shape (n_freq, n_out, n_in)
        Complex responses, frequency first.
    outputs, inputs : sequence of str, optional
        Signal names (default ``y0, y1, ...`` and ``u0, u1, ...``).
    timebase : Continuous or Discrete
        Time base the data belong to (matters for conversion and for checks
        against the Nyquist frequency).  Default continuous.
    covariance : array_like, shape (n_freq, n_out*n_in, n_out*n_in), optional
        Per-frequency covariance of ``data[k].reshape(-1)``.
    """

    omega_rad_s: NDArray[np.float64]
    data: NDArray[np.complex128]
    outputs: tuple[str, ...] = ()
    inputs: tuple[str, ...] = ()
    timebase: TimeBase = field(default_factory=Continuous)
    covariance: NDArray[np.complex128] | None = None

    def __post_init__(self) -> None:
        w = as_array(self.omega_rad_s, "omega_rad_s", ndim=1)
        d = as_array(self.data, "data", dtype=complex)
        if d.ndim == 1:
            d = d[:, None, None]
        if d.ndim != 3:
            raise ShapeError(
                f"data must have shape (n_freq, n_out, n_in) (frequency first), got {d.shape}"
            )
        if d.shape[0] != w.shape[0]:
            raise ShapeError(
                f"data has {d.shape[0]} frequencies (shape {d.shape}) but omega_rad_s has "
                f"{w.shape[0]} (shape {w.shape}); the layout is (n_freq, n_out, n_in)"
            )
        if w.size and (np.any(w < 0) or np.any(np.diff(w) <= 0)):
            raise DataError("omega_rad_s must be non-negative and strictly increasing")
        nyq = self.timebase.nyquist_rad_s
        if isinstance(self.timebase, Discrete) and w.size and w[-1] > nyq * (1 + 1e-12):
            raise DataError(
                f"frequency {w[-1] / (2 * np.pi):.6g} Hz lies above the Nyquist frequency "
                f"{self.timebase.nyquist_rad_s / (2 * np.pi):.6g} Hz of the discrete time base"
            )
        outs = tuple(self.outputs) or _default_names("y", d.shape[1])
        ins = tuple(self.inputs) or _default_names("u", d.shape[2])
        if len(outs) != d.shape[1] or len(ins) != d.shape[2]:
            raise ShapeError(
                f"names do not match data shape {d.shape}: {len(outs)} output names, "
                f"{len(ins)} input names"
            )
        cov = self.covariance
        if cov is not None:
            n = d.shape[1] * d.shape[2]
            cov = as_array(cov, "covariance", shape=(d.shape[0], n, n), dtype=complex)
        w.setflags(write=False)
        d = np.array(d, copy=True)
        d.setflags(write=False)
        object.__setattr__(self, "omega_rad_s", w)
        object.__setattr__(self, "data", d)
        object.__setattr__(self, "outputs", outs)
        object.__setattr__(self, "inputs", ins)
        if cov is not None:
            cov = np.array(cov, copy=True)
            cov.setflags(write=False)
            object.__setattr__(self, "covariance", cov)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_hz(
        cls,
        freqs_hz: ArrayLike,
        data: ArrayLike,
        **kwargs: object,
    ) -> FrequencyResponse:
        """Build from frequencies in Hz (converted to rad/s inside)."""
        f = as_array(freqs_hz, "freqs_hz", ndim=1)
        return cls(2 * np.pi * f, data, **kwargs)  # type: ignore[arg-type]

    @classmethod
    def from_system(
        cls,
        sys: control.LTI,
        omega_rad_s: ArrayLike,
        *,
        outputs: Sequence[str] = (),
        inputs: Sequence[str] = (),
    ) -> FrequencyResponse:
        """Evaluate a python-control system on a frequency grid in rad/s (the grid evaluator).

        State space: one batched solve over the grid
        (:func:`inferctl.lti.ssops.freqresp_matrices`); transfer functions: polynomial
        evaluation per element.  The numbers do not depend on whether python-control finds
        slycot.

        Parameters
        ----------
        sys : control.StateSpace or control.TransferFunction
            System, continuous or discrete.
        omega_rad_s : array_like, shape (n_freq,)
            Strictly increasing, non-negative frequencies in rad/s (below Nyquist in
            discrete time).
        outputs, inputs : sequence of str
            Signal names (default: the system's labels).

        Returns
        -------
        FrequencyResponse
            ``G(j omega)`` or ``G(exp(j omega ts_s))``, frequency first.

        Raises
        ------
        DataError
            If a grid point lies on a pole.

        Examples
        --------
        >>> import control
        >>> G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> F = FrequencyResponse.from_system(G, [0.0, 1.0])
        >>> F.shape, F.n_freq
        ((1, 1), 2)
        >>> complex(F.data[1, 0, 0])
        (0.5-0.5j)
        """
        w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
        tb = timebase_of(sys)
        pts = eval_points(tb, w)
        outs = tuple(outputs) or _names_of(sys, "output")
        ins = tuple(inputs) or _names_of(sys, "input")
        if isinstance(sys, control.StateSpace):
            return cls(w, freqresp_matrices(*ss_data(sys), pts), outs, ins, tb)
        if isinstance(sys, control.TransferFunction):
            data = np.empty((w.size, sys.noutputs, sys.ninputs), dtype=complex)
            for i in range(sys.noutputs):
                for j in range(sys.ninputs):
                    data[:, i, j] = (np.polyval(np.asarray(sys.num[i][j], dtype=float), pts)
                                     / np.polyval(np.asarray(sys.den[i][j], dtype=float), pts))
            return cls(w, data, outs, ins, tb)
        vals = np.asarray(sys(pts, squeeze=False))  # (n_out, n_in, n_freq)
        return cls(w, np.moveaxis(vals, -1, 0), outs, ins, tb)

    @classmethod
    def from_control(cls, frd: control.FrequencyResponseData) -> FrequencyResponse:
        """Convert a python-control ``FrequencyResponseData`` (layout (out, in, freq))."""
        w = np.asarray(frd.omega, dtype=float)
        d = np.asarray(getattr(frd, "frdata", None) if hasattr(frd, "frdata") else frd.fresp)
        tb = timebase_of(frd)
        return cls(w, np.moveaxis(d, -1, 0), _names_of(frd, "output"), _names_of(frd, "input"), tb)

    def to_control(self) -> control.FrequencyResponseData:
        """Convert to python-control ``FrequencyResponseData`` (covariance is dropped).

        Returns
        -------
        control.FrequencyResponseData
            Layout ``(out, in, freq)``.
        """
        return control.frd(
            np.moveaxis(np.asarray(self.data), 0, -1),
            np.asarray(self.omega_rad_s),
            dt=self.timebase.to_control_dt(),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
        )

    # ------------------------------------------------------------------ basic properties
    def variance(self) -> NDArray[np.float64]:
        """Return the per-element variance (zeros if no covariance).

        Returns
        -------
        ndarray, shape (n_freq, n_out, n_in)
            Variances.
        """
        n_out, n_in = self.shape
        if self.covariance is None:
            return np.zeros((self.n_freq, n_out, n_in))
        diag = np.real(np.diagonal(self.covariance, axis1=1, axis2=2))
        return diag.reshape(self.n_freq, n_out, n_in)

    def std(self) -> NDArray[np.float64]:
        """Return the per-element standard deviation.

        Returns
        -------
        ndarray, shape (n_freq, n_out, n_in)
            Standard deviations.
        """
        return np.sqrt(np.maximum(self.variance(), 0.0))

    # ------------------------------------------------------------------ indexing
    def _resolve(self, idx: _Index, names: tuple[str, ...], what: str) -> list[int]:
        if isinstance(idx, slice):
            return list(range(len(names)))[idx]
        items = [idx] if isinstance(idx, (int, str, np.integer)) else list(idx)
        out: list[int] = []
        for it in items:
            if isinstance(it, str):
                if it not in names:
                    raise KeyError(f"no {what} named {it!r}; {what}s are {list(names)}")
                out.append(names.index(it))
            else:
                k = int(it)
                if not -len(names) <= k < len(names):
                    raise IndexError(f"{what} index {k} out of range for {len(names)} {what}s")
                out.append(k % len(names))
        return out

    def sel(self, outputs: _Index = slice(None), inputs: _Index = slice(None)) -> FrequencyResponse:
        """Select outputs and inputs by name or index; keeps the matrix shape.

        Parameters
        ----------
        outputs, inputs : int, str, slice or sequence of int/str
            Selection.

        Returns
        -------
        FrequencyResponse
            The sub-response (covariance restricted accordingly).
        """
        io = self._resolve(outputs, self.outputs, "output")
        ii = self._resolve(inputs, self.inputs, "input")
        d = self.data[:, io][:, :, ii]
        cov = None
        if self.covariance is not None:
            n_in = self.shape[1]
            flat = [o * n_in + i for o in io for i in ii]
            cov = self.covariance[:, flat][:, :, flat]
        return FrequencyResponse(
            self.omega_rad_s,
            d,
            tuple(self.outputs[k] for k in io),
            tuple(self.inputs[k] for k in ii),
            self.timebase,
            cov,
        )

    def __getitem__(self, key: tuple[_Index, _Index]) -> FrequencyResponse:
        """``frd["z", "u"]`` or ``frd[0:2, 0]``: same as :meth:`sel`."""
        if not isinstance(key, tuple) or len(key) != 2:
            raise ShapeError("index a FrequencyResponse as frd[outputs, inputs]")
        return self.sel(key[0], key[1])

    def response(self, output: int | str = 0, input: int | str = 0) -> NDArray[np.complex128]:  # noqa: A002
        """Return the SISO response from ``input`` to ``output`` as a 1-D complex array.

        Parameters
        ----------
        output, input : int or str
            Output and input (index or name).

        Returns
        -------
        ndarray of complex, shape (n_freq,)
            The response.
        """
        io = self._resolve(output, self.outputs, "output")[0]
        ii = self._resolve(input, self.inputs, "input")[0]
        return np.asarray(self.data[:, io, ii])

    # ------------------------------------------------------------------ algebra (ResponseAlgebra)
    def with_data(
        self,
        data: ArrayLike,
        *,
        outputs: Sequence[str] = (),
        inputs: Sequence[str] = (),
        covariance: ArrayLike | None = None,
    ) -> FrequencyResponse:
        """Return a response on the same grid and time base with new data.

        Parameters
        ----------
        data : array_like, shape (n_freq, n_out, n_in)
            New data.
        outputs, inputs : sequence of str
            Names (default ``y0, ...``, ``u0, ...``).
        covariance : array_like, optional
            New covariance (default none).

        Returns
        -------
        FrequencyResponse
            The new response.
        """
        # __post_init__ normalizes data/covariance to complex arrays (the fields' types).
        return FrequencyResponse(
            self.omega_rad_s,
            cast(NDArray[np.complex128], data),
            tuple(outputs),
            tuple(inputs),
            self.timebase,
            cast("NDArray[np.complex128] | None", covariance),
        )

    def __repr__(self) -> str:
        f = self.freqs_hz
        rng = f"{f[0]:.4g}..{f[-1]:.4g} Hz" if f.size else "empty"
        return (
            f"FrequencyResponse({self.n_freq} freqs {rng}, outputs={list(self.outputs)}, "
            f"inputs={list(self.inputs)}, {self.timebase}, "
            f"covariance={'yes' if self.covariance is not None else 'no'})"
        )


def _names_of(sys: object, kind: str) -> tuple[str, ...]:
    labels = getattr(sys, f"{kind}_labels", None)
    return tuple(labels) if labels else ()


def stack(
    blocks: Sequence[Sequence[FrequencyResponse]],
) -> FrequencyResponse:
    """Return the block matrix of responses on one grid: ``stack([[A, B], [C, D]])``.

    Parameters
    ----------
    blocks : sequence of sequence of FrequencyResponse
        Rows of blocks on one grid (covariance dropped).

    Returns
    -------
    FrequencyResponse
        The block matrix.

    Raises
    ------
    ShapeError
        If block sizes do not fit.
    """
    if not blocks or not blocks[0]:
        raise ShapeError("stack needs a non-empty list of rows of FrequencyResponse")
    ref = blocks[0][0]
    rows = []
    for r, row in enumerate(blocks):
        n_out = row[0].shape[0]
        for c, blk in enumerate(row):
            ref.at_grid_of(blk)
            if blk.shape[0] != n_out:
                raise ShapeError(
                    f"block ({r},{c}) has {blk.shape[0]} outputs, row {r} has {n_out}"
                )
        rows.append(np.concatenate([b.data for b in row], axis=2))
    try:
        data = np.concatenate(rows, axis=1)
    except ValueError as exc:
        raise ShapeError(
            f"rows have different numbers of inputs: {[r.shape[2] for r in rows]}"
        ) from exc
    outs = tuple(n for row in blocks for n in row[0].outputs)
    ins = tuple(n for b in blocks[0] for n in b.inputs)
    if len(set(outs)) != len(outs):
        outs = ()
    if len(set(ins)) != len(ins):
        ins = ()
    return ref.with_data(data, outputs=outs, inputs=ins)
