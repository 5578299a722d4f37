"""Per-frequency algebra and grid norms of :class:`~inferctl.lti.frd.FrequencyResponse`.

A mixin: series connection ``@`` (matrix product per frequency), sums, scaling, inverse,
para-Hermitian conjugate, and the largest singular value over the grid.  Operands may be
responses on the same grid, python-control systems (evaluated on the grid) or constant
matrices.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Self

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.lti.timebase import TimeBase, same_timebase

__all__ = ["ResponseAlgebra"]


class ResponseAlgebra:
    """Algebra and grid norms shared by frequency-response types (mixin).

    Attributes
    ----------
    omega_rad_s : ndarray
        Grid in rad/s.
    data : ndarray of complex, shape (n_freq, n_out, n_in)
        Responses.
    outputs, inputs : tuple of str
        Signal names.
    covariance : ndarray or None
        Per-frequency covariance of the vectorized response.
    timebase : Continuous or Discrete
        Time base of the data.
    """

    omega_rad_s: NDArray[np.float64]
    data: NDArray[np.complex128]
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    covariance: NDArray[np.complex128] | None
    timebase: TimeBase

    # provided by the concrete type
    @property
    def shape(self) -> tuple[int, int]:
        """``(n_out, n_in)``."""
        return int(self.data.shape[1]), int(self.data.shape[2])

    @property
    def n_freq(self) -> int:
        """Number of frequencies."""
        return int(self.data.shape[0])

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Frequencies in Hz."""
        return self.omega_rad_s / (2 * np.pi)

    @classmethod
    def from_system(cls, sys: control.LTI, omega_rad_s: ArrayLike) -> Self:
        """Evaluate a system on a grid in rad/s (implemented by the concrete type).

        Parameters
        ----------
        sys : control.LTI
            System.
        omega_rad_s : array_like
            Grid in rad/s.

        Returns
        -------
        ResponseAlgebra
            The response.
        """
        raise NotImplementedError

    def with_data(
        self,
        data: ArrayLike,
        *,
        outputs: Sequence[str] = (),
        inputs: Sequence[str] = (),
        covariance: ArrayLike | None = None,
    ) -> Self:
        """Return a response on the same grid with new data (implemented by the concrete type).

        Parameters
        ----------
        data : array_like
            New data.
        outputs, inputs : sequence of str
            Names.
        covariance : array_like, optional
            New covariance.

        Returns
        -------
        ResponseAlgebra
            The new response.
        """
        raise NotImplementedError

    def at_grid_of(self, other: ResponseAlgebra, *, rtol: float = 1e-9) -> None:
        """Raise :class:`DataError` unless ``other`` lies on the same grid and time base.

        Parameters
        ----------
        other : FrequencyResponse
            Response to compare with.
        rtol : float
            Relative tolerance on the frequencies.

        Raises
        ------
        DataError
            If grids or time bases differ.
        """
        if self.n_freq != other.n_freq or not np.allclose(
            self.omega_rad_s, other.omega_rad_s, rtol=rtol, atol=0
        ):
            raise DataError(
                f"frequency grids do not match ({self.n_freq} vs {other.n_freq} points, "
                f"{self.freqs_hz[:1]}..{self.freqs_hz[-1:]} Hz vs "
                f"{other.freqs_hz[:1]}..{other.freqs_hz[-1:]} Hz)"
            )
        if not same_timebase(self.timebase, other.timebase):
            raise DataError(f"time bases differ: {self.timebase} vs {other.timebase}")

    def _coerce(self, other: object) -> NDArray[np.complex128]:
        if isinstance(other, ResponseAlgebra):
            self.at_grid_of(other)
            return np.asarray(other.data)
        if isinstance(other, control.LTI):
            return np.asarray(type(self).from_system(other, self.omega_rad_s).data)
        arr = np.asarray(other, dtype=complex)
        if arr.ndim <= 2:
            arr = np.broadcast_to(np.atleast_2d(arr), (self.n_freq, *np.atleast_2d(arr).shape))
        return arr

    def __matmul__(self, other: object) -> Self:
        """Series connection ``self @ other`` (matrix product per frequency)."""
        b = self._coerce(other)
        if b.shape[1] != self.shape[1]:
            raise ShapeError(f"cannot multiply {self.shape} by {b.shape[1:]} per frequency")
        ins = other.inputs if isinstance(other, ResponseAlgebra) else ()
        return self.with_data(self.data @ b, outputs=self.outputs, inputs=ins)

    def __rmatmul__(self, other: object) -> Self:
        a = self._coerce(other)
        if a.shape[2] != self.shape[0]:
            raise ShapeError(f"cannot multiply {a.shape[1:]} by {self.shape} per frequency")
        return self.with_data(a @ self.data, inputs=self.inputs)

    def __add__(self, other: object) -> Self:
        b = self._coerce(other)
        if b.shape[1:] != self.data.shape[1:]:
            raise ShapeError(f"cannot add {self.shape} and {b.shape[1:]}")
        return self.with_data(self.data + b, outputs=self.outputs, inputs=self.inputs)

    __radd__ = __add__

    def __sub__(self, other: object) -> Self:
        b = self._coerce(other)
        if b.shape[1:] != self.data.shape[1:]:
            raise ShapeError(f"cannot subtract {b.shape[1:]} from {self.shape}")
        return self.with_data(self.data - b, outputs=self.outputs, inputs=self.inputs)

    def __rsub__(self, other: object) -> Self:
        return (-1.0 * self) + other

    def __mul__(self, scalar: complex) -> Self:
        """Scale by a scalar (keeps names; covariance scales by ``|scalar|**2``)."""
        s = complex(scalar)
        cov = None if self.covariance is None else self.covariance * abs(s) ** 2
        return self.with_data(self.data * s, outputs=self.outputs, inputs=self.inputs, covariance=cov)

    __rmul__ = __mul__

    def __neg__(self) -> Self:
        return -1.0 * self

    def inv(self) -> Self:
        """Return the inverse per frequency (square responses only).

        Returns
        -------
        Self
            Inputs and outputs swapped.
        """
        n_out, n_in = self.shape
        if n_out != n_in:
            raise ShapeError(f"cannot invert a non-square response of shape {self.shape}")
        return self.with_data(np.linalg.inv(self.data), outputs=self.inputs, inputs=self.outputs)

    def conj_transpose(self) -> Self:
        """Return the pointwise conjugate transpose (the para-Hermitian conjugate on the boundary).

        Returns
        -------
        Self
            Inputs and outputs swapped.
        """
        return self.with_data(
            np.conj(np.swapaxes(self.data, 1, 2)), outputs=self.inputs, inputs=self.outputs
        )

    # ------------------------------------------------------------------ norms
    def sigma_max(self) -> NDArray[np.float64]:
        """Return the largest singular value per frequency.

        Returns
        -------
        ndarray, shape (n_freq,)
            ``sigma_max`` on the grid.
        """
        n_out, n_in = self.shape
        if n_out == 1 or n_in == 1:
            return np.sqrt(np.sum(np.abs(self.data) ** 2, axis=(1, 2)))
        return np.asarray(np.linalg.svd(self.data, compute_uv=False)[:, 0], dtype=float)

    def hinf_norm_grid(self) -> tuple[float, float]:
        """Return the largest singular value over the grid and where it occurs.

        Returns
        -------
        tuple of float
            ``(peak, peak_frequency_hz)``.
        """
        s = self.sigma_max()
        k = int(np.argmax(s))
        return float(s[k]), float(self.freqs_hz[k])
