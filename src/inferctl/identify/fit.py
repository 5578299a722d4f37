"""Control-relevant coprime-factor fit: RMFD + SK + Gauss-Newton + Lawson (thesis Sec. 4.4).

Parametrization (Sec. 4.4, "canonical RMFD"): for a plant with one input,

    [Nz; Ny; D](theta) = [C; B; A] (De A + Ne2 V2^{-1} B)^{-1},

with real-coefficient polynomials in the grid variable ``xi`` (``z`` or ``s``), expressed in
the orthonormal basis of :mod:`inferctl.identify.basis` (never in monomials): ``A`` of exact
degree ``n`` (the order), normalized so that its coefficient on the top basis polynomial is
one (equivalently: a fixed leading coefficient, "monic"); each row of ``[C; B]`` of degree
``n - relative_degree``.  The plant is ``G = [C; B] / A``.

Parameter count: ``n_par = n + n_out (n - relative_degree + 1)``; for the SISO-input beam
(``n_out = 2``, proper model) at order 9 that is ``9 + 2 * 10 = 29``.  (The thesis, Sec.
4.5.3, speaks of 10 parameters and 11 equi-ripple points for order 9; for approximation of
complex data with real parameters the number of extremal points of the minimax error is at
most ``n_par + 1`` (Caratheodory), and equal to it only in the real Haar case, so we report
the ``n_par + 1`` largest local maxima and how many of them lie within 1 % of the maximum.)

Criterion (eq. (4.9), (4.10)): ``sum_i w_i ||eps_i||_F^2`` with
``eps_i = W ([Nz; Ny; D]_data - [Nz; Ny; D](theta))(xi_i)``, minimized by SK then
Levenberg-Marquardt inside Lawson's iteration (see :mod:`inferctl.identify.lawson`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.crfactors import CRFactors
from inferctl.identify.lawson import RationalProblem, lawson_fit, local_maxima
from inferctl.identify.model import (
    ClosedLoopCheck,
    closed_loop_check,
    plant_state_space,
    timebase_point,
)
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete


@dataclass(frozen=True, eq=False)
class CRFit:
    """Result of :func:`fit_control_relevant` (attributes in scikit-learn style).

    Attributes
    ----------
    model_ : control.StateSpace
        Identified plant ``u -> [z, y]`` (outputs named), time base of the data.
    factors_model_ : FrequencyResponse
        Model factors ``[Nz; Ny; D](theta)`` on the grid (Fig. 4.13).
    order_ : int
        Order ``n`` (degree of ``A``).
    n_par_ : int
        Number of free real parameters.
    criterion_per_iteration_ : ndarray
        Value of (4.10) at each Lawson iteration (Fig. 4.14).
    hinf_per_iteration_ : ndarray
        Max over the grid of ``sigma_max(eps_i)`` per Lawson iteration.
    lawson_weights_ : dict[int, ndarray]
        Lawson weights after 4, 5, 15, 50 iterations (Fig. 4.15) and at the last one.
    error_sigma_ : dict[int, ndarray]
        ``sigma_max(eps_i)`` per frequency at the same iterations (Fig. 4.16).
    sigma_ : ndarray
        ``sigma_max(eps_i)`` of the returned (best) model.
    equiripple_points_ : ndarray of int
        Grid indices of the ``n_par + 1`` largest local maxima of ``sigma_``.
    equiripple_freqs_hz_ : ndarray
        Their frequencies in Hz.
    n_equiripple_1pct_ : int
        Number of local maxima within 1 % of the maximum.
    hinf_fit_error_ : float
        ``max_i sigma_max(eps_i)`` of the returned model (grid H-infinity of eq. (4.9)).
    hinf_fit_freq_hz_ : float
        Where it occurs.
    condition_number_ : float
        Condition number of the (column-scaled) last SK regression matrix.
    n_iter_ : int
        Lawson iterations run.
    best_iteration_ : int
        Lawson iteration of the returned model (smallest max error).
    converged_ : bool
        Lawson weights stopped changing (tolerance) or the fit is exact.
    closed_loop_ : ClosedLoopCheck or None
        Stability of the fitted ``Gy`` under ``K_exp`` (if ``K_exp`` was given).
    stable_under_K_exp_ : bool or None
        Shortcut for ``closed_loop_.stable``.
    basis_ : OrthonormalBasis
        The basis of the returned model.
    coefficients_ : list of ndarray
        Basis coefficients of ``[C; B; A]`` rows.
    hinf_polish_per_iteration_ : ndarray
        Max error per iteration of the minimax polish after Lawson (non-increasing; its
        last entry is ``hinf_fit_error_`` when the polish ran).
    """

    model_: control.StateSpace
    factors_model_: FrequencyResponse
    order_: int
    n_par_: int
    criterion_per_iteration_: NDArray[np.float64]
    hinf_per_iteration_: NDArray[np.float64]
    lawson_weights_: dict[int, NDArray[np.float64]]
    error_sigma_: dict[int, NDArray[np.float64]]
    sigma_: NDArray[np.float64]
    equiripple_points_: NDArray[np.intp]
    equiripple_freqs_hz_: NDArray[np.float64]
    n_equiripple_1pct_: int
    hinf_fit_error_: float
    hinf_fit_freq_hz_: float
    condition_number_: float
    n_iter_: int
    best_iteration_: int
    converged_: bool
    closed_loop_: ClosedLoopCheck | None
    stable_under_K_exp_: bool | None
    basis_: OrthonormalBasis
    coefficients_: list[NDArray[np.float64]]
    hinf_polish_per_iteration_: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


def equiripple(sigma: NDArray, n_points: int) -> tuple[NDArray[np.intp], int]:
    """Return the indices of the ``n_points`` largest local maxima of ``sigma`` and the count within 1 %."""
    lm = local_maxima(sigma)
    order = lm[np.argsort(sigma[lm])[::-1]]
    top = order[:n_points]
    n1 = int(np.sum(sigma[lm] >= 0.99 * np.max(sigma)))
    return np.sort(top), n1


def _stabilized_by(
    K: control.LTI, n_out: int, n_y: int, tb: object
) -> Callable[[OrthonormalBasis, list[NDArray]], bool]:
    """Cheap closed-loop test (numpy only) of ``u = -K y`` on a candidate ``[C; B] / A``.

    Same convention as :func:`~inferctl.identify.model.closed_loop_check`; used as the
    admissibility guard of the Lawson / minimax iterations.
    """
    Ks = control.ss(K)
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (Ks.A, Ks.B, Ks.C, Ks.D))
    discrete = isinstance(tb, Discrete)

    def ok(basis: OrthonormalBasis, coefs: list[NDArray]) -> bool:
        n = basis.degree
        nums = np.zeros((n_out, n + 1))
        for r in range(n_out):
            nums[r, : coefs[r].size] = coefs[r]
        try:
            A, B, C, D = basis.realize(nums, coefs[-1])
        except DataError:
            return False
        Cy, Dy = C[n_out - n_y :], D[n_out - n_y :]
        try:
            E = np.linalg.inv(np.eye(Dk.shape[0]) + Dk @ Dy)
        except np.linalg.LinAlgError:
            return False
        nk = Ak.shape[0]
        Acl = np.zeros((n + nk, n + nk))
        Acl[:n, :n] = A - B @ E @ Dk @ Cy
        Acl[:n, n:] = -B @ E @ Ck
        Acl[n:, :n] = Bk @ (Cy - Dy @ E @ Dk @ Cy)
        Acl[n:, n:] = Ak - Bk @ Dy @ E @ Ck
        if not np.all(np.isfinite(Acl)):
            return False
        ev = np.linalg.eigvals(Acl)
        return bool(np.max(np.abs(ev)) < 1 - 1e-9) if discrete else bool(np.max(ev.real) < -1e-9)

    return ok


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
    """Assemble the :class:`RationalProblem` of the RMFD fit (rows ``[C; B; A]``, eq. (4.8)).

    ``shaping`` (shape (N, R), optional) is a known per-frequency diagonal row scaling
    ``D_k`` of the model factors: the factors are those of the shaped plant
    ``D [G; I]`` (e.g. ``diag(alpha W1, W1, 1)`` for the loop-shaping weights of eq. 4.18,
    4.20), fitted with the *unshaped* polynomials ``P = [C; B; A]``::

        eps_k = W (F_k - D_k P_k / (L_k D_k P_k))
              = (W D_k) (D_k^{-1} F_k - P_k / ((L_k D_k) P_k)),

    i.e. the same generic problem with ``F' = D^{-1} F``, ``L' = L D`` and ``W' = W D``.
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


def fit_control_relevant(
    factors: CRFactors,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike = 1.0,
    *,
    order: int,
    n_lawson: int = 50,
    relative_degree: int = 0,
    K_exp: control.LTI | None = None,
    on_unstable: Literal["flag", "raise"] = "flag",
    max_sk: int = 20,
    max_gn: int = 20,
    lawson_tol: float = 1e-6,
    max_polish: int = 30,
    snapshots: Sequence[int] = (4, 5, 15, 50),
    output_names: Sequence[str] | None = None,
    shaping: ArrayLike | None = None,
) -> CRFit:
    """Fit the control-relevant coprime factors (eq. (4.9)) with Lawson + SK + GN (Sec. 4.4).

    Parameters
    ----------
    factors : CRFactors
        Data factors ``[Nz; Ny; D]`` and the weight ``W`` (from
        :func:`~inferctl.identify.crfactors.control_relevant_factors`).
    De, Ne2 : FrequencyResponse
        Blocks of the co-inner LCF of ``[K1 V3, K2 V2, V1]`` on the same grid.
    V2 : array_like
        Constant weight ``V2``.
    order : int
        Model order ``n`` (degree of ``A``).
    n_lawson : int
        Maximum number of Lawson iterations (thesis: 50).
    relative_degree : int
        ``deg A - deg [C; B]`` (0: proper model; 1: strictly proper).
    K_exp : control.LTI, optional
        Experimental controller; if given, the closed loop of the fitted ``Gy`` with it is
        checked (:attr:`CRFit.stable_under_K_exp_`).
    on_unstable : {"flag", "raise"}
        What to do when ``K_exp`` does not stabilize the fitted model: set the flag, or
        raise :class:`~inferctl.errors.DataError`.
    max_sk, max_gn, lawson_tol, snapshots
        Passed to :func:`~inferctl.identify.lawson.lawson_fit`.
    max_polish : int
        Trust-region LP iterations on the max error after Lawson
        (:func:`~inferctl.identify.lawson.minimax_polish`; 0 switches it off).  With
        ``K_exp``, Lawson and the polish accept only iterates whose ``Gy`` is stabilized by
        ``K_exp`` (iteration 1 excepted), which rules out denominators with zeros near the
        unit circle between grid points.
    output_names : sequence of str, optional
        Output names of the model (default: factor names without the leading ``N``).
    shaping : array_like, shape (n_freq, n_out + 1), optional
        Known diagonal row scaling of the model factors (see :func:`build_problem`): the
        data are factors of the shaped plant, the model is the unshaped plant.

    Returns
    -------
    CRFit

    Raises
    ------
    DataError
        Order too high for the grid (``n_par >= 2 n_freq``; the message prints both),
        grids that do not match, or (``on_unstable="raise"``) a model not stabilized by
        ``K_exp``.
    ShapeError
        Shapes that do not fit.
    """
    prob = build_problem(factors, De, Ne2, V2, order=order, relative_degree=relative_degree,
                         shaping=shaping)
    admissible = None
    if K_exp is not None:
        admissible = _stabilized_by(K_exp, factors.n_out, Ne2.shape[1], factors.data.timebase)
    res = lawson_fit(
        prob,
        n_lawson=n_lawson,
        max_sk=max_sk,
        max_gn=max_gn,
        lawson_tol=lawson_tol,
        snapshots=snapshots,
        admissible=admissible,
        max_polish=max_polish,
    )
    n = prob.n
    nums = np.zeros((factors.n_out, n + 1))
    for r in range(factors.n_out):
        nums[r, : res.theta[r].size] = res.theta[r]
    A, B, C, D = res.basis.realize(nums, res.theta[-1])
    tb = factors.data.timebase
    names = list(output_names) if output_names is not None else [
        o[1:] if o.startswith("N") else o for o in factors.data.outputs[: factors.n_out]
    ]
    model = plant_state_space(A, B, C, D, tb, outputs=names)
    Fm = res.values / np.sum(prob.L * res.values, axis=1)[:, None]
    if shaping is not None:
        Fm = Fm * np.asarray(shaping)  # model factors in the coordinates of the data
    factors_model = factors.data.with_data(
        Fm[:, :, None], outputs=factors.data.outputs, inputs=factors.data.inputs
    )
    idx, n1 = equiripple(res.sigma, prob.n_par + 1)
    k = int(np.argmax(res.sigma))
    cl = None
    if K_exp is not None:
        cl = closed_loop_check(model, K_exp, n_y=Ne2.shape[1])
        if not cl.stable and on_unstable == "raise":
            raise DataError(
                f"K_exp does not stabilize the fitted order-{n} model (closed-loop spectral "
                f"radius / max real part {cl.margin:.6g}); try another order or more data"
            )
    return CRFit(
        model_=model,
        factors_model_=factors_model,
        order_=n,
        n_par_=prob.n_par,
        criterion_per_iteration_=res.criterion,
        hinf_per_iteration_=res.hinf,
        lawson_weights_=res.weights_snapshots,
        error_sigma_=res.sigma_snapshots,
        sigma_=res.sigma,
        equiripple_points_=idx,
        equiripple_freqs_hz_=factors.data.freqs_hz[idx],
        n_equiripple_1pct_=n1,
        hinf_fit_error_=float(res.sigma[k]),
        hinf_fit_freq_hz_=float(factors.data.freqs_hz[k]),
        condition_number_=res.condition_number,
        n_iter_=res.n_iter,
        best_iteration_=res.best_iteration,
        converged_=res.converged,
        closed_loop_=cl,
        stable_under_K_exp_=None if cl is None else cl.stable,
        basis_=res.basis,
        coefficients_=res.theta,
        hinf_polish_per_iteration_=res.hinf_polish,
    )
