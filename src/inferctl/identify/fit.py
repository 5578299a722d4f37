"""Control-relevant coprime-factor fit: RMFD + SK + Levenberg-Marquardt + Lawson (thesis Sec. 4.4).

The plant ``G = [C; B] / A`` is fitted through its control-relevant coprime factors
``[Nz; Ny; D](theta) = [C; B; A] (De A + Ne2 V2^{-1} B)^{-1}`` (the canonical RMFD of
Sec. 4.4, eq. (4.8)) in the criterion (4.9)/(4.10), with real-coefficient polynomials in an
orthonormal basis (:mod:`inferctl.identify.basis`) and a monic denominator ``A`` of degree
``n``.  Parametrization, parameter count (``n_par = n + n_out (n - relative_degree + 1)``,
29 for the beam at order 9) and the equi-ripple count are derived in
``docs/identification.md``, Sec. "Parametrization".  The steps:
:func:`~inferctl.identify.rmfd.build_problem`, :func:`~inferctl.identify.lawson.lawson_fit`,
:func:`~inferctl.identify.polish.polish_result`, then the model, its factors and the
diagnostics (:class:`CRFit`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.crfactors import CRFactors
from inferctl.identify.diagnostics import equiripple
from inferctl.identify.lawson import LawsonOptions, lawson_fit
from inferctl.identify.model import ClosedLoopCheck, closed_loop_check, stabilization_guard
from inferctl.identify.polish import PolishOptions, polish_result
from inferctl.identify.rmfd import build_problem, model_factors_on_grid, realize_model
from inferctl.lti.frd import FrequencyResponse

__all__ = ["CRFit", "FitOptions", "fit_control_relevant"]


@dataclass(frozen=True)
class FitOptions:
    """Options of :func:`fit_control_relevant`.

    Attributes
    ----------
    lawson : LawsonOptions
        Lawson / SK / Levenberg-Marquardt options (thesis: 50 Lawson iterations).
    polish : PolishOptions
        Minimax polish after Lawson (``PolishOptions(max_iter=0)`` switches it off).
    relative_degree : int
        ``deg A - deg [C; B]`` (0: proper model; 1: strictly proper).
    on_unstable : {"flag", "raise"}
        When ``K_exp`` does not stabilize the fitted model: set
        :attr:`CRFit.stable_under_K_exp`, or raise :class:`~inferctl.errors.DataError`.
    """

    lawson: LawsonOptions = field(default_factory=LawsonOptions)
    polish: PolishOptions = field(default_factory=PolishOptions)
    relative_degree: int = 0
    on_unstable: Literal["flag", "raise"] = "flag"

    def __post_init__(self) -> None:
        if self.on_unstable not in ("flag", "raise"):
            raise DataError(f"on_unstable must be 'flag' or 'raise', got {self.on_unstable!r}")


@dataclass(frozen=True, eq=False)
class CRFit:
    """Result of :func:`fit_control_relevant`.

    Attributes
    ----------
    model : control.StateSpace
        Identified plant ``u -> [z, y]`` (outputs named), time base of the data.
    factors_model : FrequencyResponse
        Model factors ``[Nz; Ny; D](theta)`` on the grid (Fig. 4.13).
    order : int
        Order ``n`` (degree of ``A``).
    n_par : int
        Number of free real parameters.
    criterion_per_iteration : ndarray
        Value of (4.10) at each Lawson iteration (Fig. 4.14).
    hinf_per_iteration : ndarray
        Max over the grid of ``sigma_max(eps_i)`` per Lawson iteration.
    lawson_weights : dict[int, ndarray]
        Lawson weights after 4, 5, 15, 50 iterations (Fig. 4.15) and at the last one.
    error_sigma : dict[int, ndarray]
        ``sigma_max(eps_i)`` per frequency at the same iterations (Fig. 4.16).
    sigma : ndarray
        ``sigma_max(eps_i)`` of the returned (best) model.
    equiripple_points : ndarray of int
        Grid indices of the ``n_par + 1`` largest local maxima of ``sigma``.
    equiripple_freqs_hz : ndarray
        Their frequencies in Hz.
    n_equiripple_1pct : int
        Number of local maxima within 1 % of the maximum.
    hinf_fit_error : float
        ``max_i sigma_max(eps_i)`` of the returned model (grid H-infinity of eq. (4.9)).
    hinf_fit_freq_hz : float
        Where it occurs, in Hz.
    condition_number : float
        Condition number of the (column-scaled) last SK regression matrix.
    n_iter : int
        Lawson iterations run.
    best_iteration : int
        Lawson iteration of the returned model (smallest max error).
    converged : bool
        Lawson's iteration converged (weights or max error) or the fit is exact.
    stop_reason : str
        Why Lawson's iteration stopped (:class:`~inferctl.identify.lawson.LawsonResult`):
        ``"cap"`` means ``n_lawson`` was reached while the max error still improved.
    closed_loop : ClosedLoopCheck or None
        Stability of the fitted ``Gy`` under ``K_exp`` (if ``K_exp`` was given).
    stable_under_K_exp : bool or None
        Shortcut for ``closed_loop.stable``.
    basis : OrthonormalBasis
        The basis of the returned model.
    coefficients : list of ndarray
        Basis coefficients of ``[C; B; A]`` rows.
    hinf_polish_per_iteration : ndarray
        Max error per iteration of the minimax polish after Lawson (non-increasing; its
        last entry is ``hinf_fit_error`` when the polish ran).
    """

    model: control.StateSpace
    factors_model: FrequencyResponse
    order: int
    n_par: int
    criterion_per_iteration: NDArray[np.float64]
    hinf_per_iteration: NDArray[np.float64]
    lawson_weights: dict[int, NDArray[np.float64]]
    error_sigma: dict[int, NDArray[np.float64]]
    sigma: NDArray[np.float64]
    equiripple_points: NDArray[np.intp]
    equiripple_freqs_hz: NDArray[np.float64]
    n_equiripple_1pct: int
    hinf_fit_error: float
    hinf_fit_freq_hz: float
    condition_number: float
    n_iter: int
    best_iteration: int
    converged: bool
    closed_loop: ClosedLoopCheck | None
    stable_under_K_exp: bool | None
    basis: OrthonormalBasis
    coefficients: list[NDArray[np.float64]]
    hinf_polish_per_iteration: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    stop_reason: str = "cap"


def _closed_loop(
    model: control.StateSpace, K_exp: control.LTI | None, n_y: int, order: int, on_unstable: str
) -> ClosedLoopCheck | None:
    """Check the closed loop of the fitted ``Gy`` with ``K_exp``; raise if asked to and unstable."""
    if K_exp is None:
        return None
    cl = closed_loop_check(model, K_exp, n_y=n_y)
    if not cl.stable and on_unstable == "raise":
        raise DataError(
            f"K_exp does not stabilize the fitted order-{order} model (closed-loop spectral "
            f"radius / max real part {cl.margin:.6g}); try another order or more data"
        )
    return cl


def fit_control_relevant(
    factors: CRFactors,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike = 1.0,
    *,
    order: int,
    options: FitOptions | None = None,
    K_exp: control.LTI | None = None,
    shaping: ArrayLike | None = None,
    output_names: Sequence[str] | None = None,
) -> CRFit:
    """Fit the control-relevant coprime factors (eq. (4.9)) by Lawson + SK + LM and a minimax polish.

    The steps (Sec. 4.4; ``docs/identification.md``):
    :func:`~inferctl.identify.rmfd.build_problem`, :func:`~inferctl.identify.lawson.lawson_fit`
    (eq. (4.10) and Lawson's update), :func:`~inferctl.identify.polish.polish_result`,
    :func:`~inferctl.identify.rmfd.realize_model`, the closed-loop check with ``K_exp`` and
    the equi-ripple diagnostics.  With ``K_exp``, Lawson and the polish accept only iterates
    whose ``Gy`` is stabilized by ``K_exp`` (iteration 1 excepted), which rules out
    denominators with zeros between grid points near the unit circle.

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
    options : FitOptions, optional
        Lawson, polish and model-structure options (default :class:`FitOptions`).
    K_exp : control.LTI, optional
        Experimental controller; if given, the closed loop of the fitted ``Gy`` with it is
        checked (:attr:`CRFit.stable_under_K_exp`) and used as the guard.
    shaping : array_like, shape (n_freq, n_out + 1), optional
        Known diagonal row scaling of the model factors (see
        :func:`~inferctl.identify.rmfd.build_problem`): the data are factors of the shaped
        plant, the model is the unshaped plant.
    output_names : sequence of str, optional
        Output names of the model (default: factor names without the leading ``N``).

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

    Examples
    --------
    A second-order plant ``u -> [z, y]`` under a static ``K_exp = 0.5``; the co-inner
    factorization of the static row ``[1.25 K, K, 1]`` is constant, ``De = 1 / ||row||``:

    >>> import control
    >>> import numpy as np
    >>> from inferctl.identify import control_relevant_factors, fit_control_relevant
    >>> from inferctl.lti.frd import FrequencyResponse
    >>> ts, k = 1e-3, 0.5
    >>> G = control.ss([[1.6, -0.8], [1.0, 0.0]], [[1.0], [0.0]],
    ...                [[0.1, 0.05], [0.2, -0.1]], [[0.0], [0.0]], dt=ts)
    >>> om = 2 * np.pi * np.linspace(1.0, 499.0, 200)
    >>> Gfr = FrequencyResponse.from_system(G, om)
    >>> Gf = Gfr.data[:, :, 0]
    >>> S = 1.0 / (1.0 + k * Gf[:, 1])
    >>> cl = Gfr.with_data(np.stack([Gf[:, 0] * S, Gf[:, 1] * S, S], 1)[:, :, None],
    ...                    outputs=("z", "y", "u"), inputs=("r_u",))
    >>> de = 1.0 / np.sqrt(1.0 + (1.25**2 + 1.0) * k**2)
    >>> De = Gfr.with_data(np.full((om.size, 1, 1), de + 0j), outputs=("h",), inputs=("h",))
    >>> Ne2 = De.with_data(De.data * k)
    >>> fac = control_relevant_factors(cl, De, W=[1.25, 1.0, 1.0])
    >>> fit = fit_control_relevant(fac, De, Ne2, order=2, K_exp=control.ss([], [], [], [[k]], dt=ts))
    >>> fit.order, fit.n_par, fit.stable_under_K_exp
    (2, 8, True)
    >>> bool(fit.hinf_fit_error < 1e-9)
    True
    """
    opts = FitOptions() if options is None else options
    prob = build_problem(factors, De, Ne2, V2, order=order, relative_degree=opts.relative_degree,
                         shaping=shaping)
    n_y = Ne2.shape[1]
    tb = factors.data.timebase
    admissible = None if K_exp is None else stabilization_guard(K_exp, factors.n_out, n_y, tb)
    res = lawson_fit(prob, opts.lawson, admissible=admissible)
    res = polish_result(prob, res, opts.polish, exact_tol=opts.lawson.exact_tol, admissible=admissible)
    names = list(output_names) if output_names is not None else [
        o[1:] if o.startswith("N") else o for o in factors.data.outputs[: factors.n_out]
    ]
    model = realize_model(res, factors.n_out, tb, names)
    idx, n1 = equiripple(res.sigma, prob.n_par + 1)
    k = int(np.argmax(res.sigma))
    cl = _closed_loop(model, K_exp, n_y, prob.n, opts.on_unstable)
    return CRFit(
        model=model,
        factors_model=model_factors_on_grid(prob, res, factors, shaping),
        order=prob.n,
        n_par=prob.n_par,
        criterion_per_iteration=res.criterion,
        hinf_per_iteration=res.hinf,
        lawson_weights=res.weights_snapshots,
        error_sigma=res.sigma_snapshots,
        sigma=res.sigma,
        equiripple_points=idx,
        equiripple_freqs_hz=factors.data.freqs_hz[idx],
        n_equiripple_1pct=n1,
        hinf_fit_error=float(res.sigma[k]),
        hinf_fit_freq_hz=float(factors.data.freqs_hz[k]),
        condition_number=res.condition_number,
        n_iter=res.n_iter,
        best_iteration=res.best_iteration,
        converged=res.converged,
        stop_reason=res.stop_reason,
        closed_loop=cl,
        stable_under_K_exp=None if cl is None else cl.stable,
        basis=res.basis,
        coefficients=res.theta,
        hinf_polish_per_iteration=res.hinf_polish,
    )
