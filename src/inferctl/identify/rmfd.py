"""The canonical RMFD of the control-relevant fit as a rational problem, and back (Sec. 4.4).

:func:`build_problem` turns the control-relevant factors of eq. (4.8) into a
:class:`~inferctl.identify.rational.RationalProblem` with rows ``[C; B; A]`` and denominator
rows ``[0, Ne2 V2^{-1}, De]``; :func:`realize_model` turns fitted coefficients into the
state-space plant ``[C; B] / A``; :func:`model_factors_on_grid` gives the model factors
(``docs/identification.md``, Sec. "Parametrization" and "Shaped coordinates").
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.identify.crfactors import CRFactors
from inferctl.identify.lawson import LawsonResult
from inferctl.identify.model import plant_state_space, timebase_point
from inferctl.identify.rational import RationalProblem
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import TimeBase

__all__ = ["build_problem", "model_factors_on_grid", "realize_model"]


def _as_V2(V2: ArrayLike, n_y: int) -> NDArray[np.float64]:
    V = np.atleast_2d(as_array(V2, "V2"))
    if V.shape == (1, 1):
        V = V[0, 0] * np.eye(n_y)
    if V.shape != (n_y, n_y):
        raise ShapeError(f"V2 must be a scalar or {n_y}x{n_y}, got {V.shape}")
    return V


def build_problem(
    factors: CRFactors,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike,
    *,
    order: int,
    relative_degree: int = 0,
    shaping: ArrayLike | None = None,
) -> RationalProblem:
    """Assemble the :class:`~inferctl.identify.rational.RationalProblem` of the RMFD fit (eq. (4.8)).

    Rows ``P = [C; B; A]``, denominator rows ``L_k = [0, Ne2_k V2^{-1}, De_k]``.  A known
    diagonal row scaling ``D_k`` of the factors (``shaping``, e.g. ``diag(alpha W1, W1, 1)``
    for the loop-shaping weights of eq. (4.18), (4.20)) is folded in as ``F' = D^{-1} F``,
    ``L' = L D``, ``W' = W D`` (``docs/identification.md``, Sec. "Shaped coordinates").

    Parameters
    ----------
    factors : CRFactors
        Data factors ``[Nz; Ny; D]`` and the weight ``W``.
    De, Ne2 : FrequencyResponse
        Blocks of the co-inner LCF on the grid of ``factors`` (``1 x 1`` and ``1 x n_y``).
    V2 : array_like
        Constant weight ``V2`` (scalar or ``n_y x n_y``).
    order : int
        Model order ``n``.
    relative_degree : int
        ``deg A - deg [C; B]``.
    shaping : array_like, shape (n_freq, n_out + 1), optional
        Known nonzero diagonal row scaling of the model factors.

    Returns
    -------
    RationalProblem

    Raises
    ------
    ShapeError
        Plants with more than one input, or shapes that do not fit.
    DataError
        Grids that differ, an invalid order, or a zero in ``shaping``.
    """
    F = factors.data
    if factors.n_u != 1:
        raise ShapeError(
            f"the RMFD fit is implemented for plants with one input (scalar denominator A); "
            f"got n_u = {factors.n_u}"
        )
    for name, other in (("De", De), ("Ne2", Ne2)):
        try:
            F.at_grid_of(other)
        except DataError as exc:
            raise DataError(f"{name} and the factor data are not on the same grid: {exc}") from exc
    n_y = Ne2.shape[1]
    if De.shape != (1, 1) or Ne2.shape[0] != 1 or n_y > factors.n_out:
        raise ShapeError(
            f"De must be 1x1 and Ne2 1 x n_y with n_y <= n_out = {factors.n_out}; got De "
            f"{De.shape}, Ne2 {Ne2.shape}"
        )
    n = int(order)
    rd = int(relative_degree)
    if n < 1 or rd < 0 or rd > n:
        raise DataError(f"need order >= 1 and 0 <= relative_degree <= order, got {order}, {rd}")
    V = _as_V2(V2, n_y)
    xi = timebase_point(F.timebase, F.omega_rad_s)
    n_z = factors.n_out - n_y
    c = (Ne2.data[:, 0, :] @ np.linalg.inv(V))  # (N, n_y)
    L = np.concatenate(
        [np.zeros((F.n_freq, n_z), dtype=complex), c, De.data[:, 0, :]], axis=1
    )
    degrees = (n - rd,) * factors.n_out + (n,)
    Fd = F.data[:, :, 0]
    W = np.asarray(factors.W, dtype=complex)
    if shaping is not None:
        Dk = as_array(shaping, "shaping", shape=(F.n_freq, Fd.shape[1]), dtype=complex)
        if np.any(Dk == 0):
            raise DataError("shaping must be nonzero at every grid frequency")
        return RationalProblem(xi, Fd / Dk, L * Dk, W[None] * Dk[:, None, :], degrees)
    return RationalProblem(xi, Fd, L, W, degrees)


def realize_model(
    res: LawsonResult, n_out: int, timebase: TimeBase, output_names: Sequence[str]
) -> control.StateSpace:
    """State-space model ``u -> [z, y]`` of a fitted RMFD ``[C; B] / A`` (comrade realization).

    Parameters
    ----------
    res : LawsonResult
        The fit (coefficients of ``[C; B; A]`` in ``res.basis``).
    n_out : int
        Rows of ``[C; B]``.
    timebase : TimeBase
        Time base of the data.
    output_names : sequence of str
        Output names of the model.

    Returns
    -------
    control.StateSpace
    """
    n = res.basis.degree
    nums = np.zeros((n_out, n + 1))
    for r in range(n_out):
        nums[r, : res.theta[r].size] = res.theta[r]
    A, B, C, D = res.basis.realize(nums, res.theta[-1])
    return plant_state_space(A, B, C, D, timebase, outputs=output_names)


def model_factors_on_grid(
    prob: RationalProblem, res: LawsonResult, factors: CRFactors, shaping: ArrayLike | None
) -> FrequencyResponse:
    """Model factors ``P / (L P)`` on the grid, in the coordinates of the data.

    Parameters
    ----------
    prob : RationalProblem
        The problem of the fit.
    res : LawsonResult
        The fit.
    factors : CRFactors
        The data factors (grid and names).
    shaping : array_like, optional
        The row scaling given to :func:`build_problem`.

    Returns
    -------
    FrequencyResponse
        ``[Nz; Ny; D](theta)`` on the grid.
    """
    Fm = res.values / np.sum(prob.L * res.values, axis=1)[:, None]
    if shaping is not None:
        Fm = Fm * np.asarray(shaping)  # model factors in the coordinates of the data
    return factors.data.with_data(Fm[:, :, None], outputs=factors.data.outputs, inputs=factors.data.inputs)
