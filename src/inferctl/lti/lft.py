"""Linear fractional transformations, the Redheffer star product and internal stability.

Conventions (Zhou-Doyle-Glover, Ch. 10; thesis Fig. 3.2, eq. (3.5), (3.13)): a
partitioned system ``P = [[P11, P12], [P21, P22]]`` has inputs ``[w; u]`` and outputs
``[z; y]``; the controller ``K`` maps ``y -> u``::

    F_l(P, K) = P11 + P12 K (I - P22 K)^{-1} P21          (lower LFT, thesis eq. (3.5))
    F_u(P, D) = P22 + P21 D (I - P11 D)^{-1} P12          (upper LFT, Fig. 3.4/3.5)

The upper LFT closes the *first* channels: ``D`` maps ``z`` (first ``n_z`` outputs) to
``w`` (first ``n_w`` inputs); the result maps ``u -> y``.

For state space the loop is closed algebraically on the realizations (so the closed-loop
state contains every state of both systems, which is what internal stability, thesis
Def. 3.1 and Prop. 3.1, is about).  The interconnection is well posed iff
``det(I - D22 Dk) != 0`` (Zhou-Doyle-Glover Lemma 5.1); otherwise :class:`DataError`.
For frequency-response data the formula is applied per frequency, vectorized over the grid.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import as_statespace, make_ss, require_same_timebase, ss_data
from inferctl.lti.stability import StabilityResult, stability_of_matrix
from inferctl.lti.timebase import TimeBase, same_timebase, timebase_of

__all__ = ["WELL_POSED_TOL", "internal_stability", "lft_lower", "lft_upper", "star_product"]

#: Smallest admissible ``sigma_min(I - D22 Dk)`` relative to 1 (well-posedness threshold).
WELL_POSED_TOL = 1e-10


def _as_plant(obj: object, n_u: int | None, n_y: int | None, name: str) -> GeneralizedPlant:
    """Return ``obj`` as a :class:`GeneralizedPlant`; a plain system needs ``n_u`` and ``n_y``."""
    if isinstance(obj, GeneralizedPlant):
        if (n_u is not None and n_u != obj.n_u) or (n_y is not None and n_y != obj.n_y):
            raise ShapeError(
                f"{name}: n_u={n_u}, n_y={n_y} contradict the plant's partition "
                f"({obj.n_u}, {obj.n_y})"
            )
        return obj
    if n_u is None or n_y is None:
        raise ShapeError(
            f"{name}: give n_u and n_y for a plain system, or pass a GeneralizedPlant"
        )
    return GeneralizedPlant(as_statespace(obj, name), n_u, n_y)


def _with_timebase(K: control.StateSpace, tb: TimeBase) -> control.StateSpace:
    """Give a static gain (which carries no time base of its own) the time base ``tb``."""
    if K.nstates or same_timebase(timebase_of(K), tb):
        return K
    return make_ss(np.zeros((0, 0)), np.zeros((0, K.ninputs)), np.zeros((K.noutputs, 0)),
                   np.asarray(K.D, dtype=float), tb)


# ---------------------------------------------------------------------------- core interconnection
def _star_matrices(
    P: tuple[NDArray[np.float64], ...],
    pu: int,
    py: int,
    K: tuple[NDArray[np.float64], ...],
    *,
    ku: int,
    ky: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Star product on realizations.

    ``P: [w1; u1] -> [z1; y1]`` with ``n(u1) = pu``, ``n(y1) = py``;
    ``K: [y2; w2] -> [u2; z2]``, i.e. its *first* ``py`` inputs take ``y1`` and its first
    ``pu`` outputs drive ``u1``; ``ku, ky`` are the sizes of ``w2`` and ``z2``.
    The loop constraint ``e = Pi f`` with ``e = [u1; y2]``, ``f = [y1; u2]`` is solved
    as ``(I - Pi D_fe) e = Pi (C_f x + D_f,ext v)`` (well posed iff the matrix is invertible).
    Returns ``(A, B, C, D)`` of the map ``[w1; w2] -> [z1; z2]`` with state ``[x_P; x_K]``.
    """
    Ap, Bp, Cp, Dp = P
    Ak, Bk, Ck, Dk = K
    npx, nkx = Ap.shape[0], Ak.shape[0]
    nw1 = Bp.shape[1] - pu
    nz1 = Cp.shape[0] - py
    # block-diagonal augmented system, inputs [w1, w2 | u1, y2], outputs [z1, z2 | y1, u2]
    A = np.block([[Ap, np.zeros((npx, nkx))], [np.zeros((nkx, npx)), Ak]])
    B_ext = np.block([[Bp[:, :nw1], np.zeros((npx, ku))], [np.zeros((nkx, nw1)), Bk[:, py:]]])
    B_e = np.block([[Bp[:, nw1:], np.zeros((npx, py))], [np.zeros((nkx, pu)), Bk[:, :py]]])
    C_ext = np.block([[Cp[:nz1], np.zeros((nz1, nkx))], [np.zeros((ky, npx)), Ck[pu:]]])
    C_f = np.block([[Cp[nz1:], np.zeros((py, nkx))], [np.zeros((pu, npx)), Ck[:pu]]])
    D_ext_ext = np.block(
        [[Dp[:nz1, :nw1], np.zeros((nz1, ku))], [np.zeros((ky, nw1)), Dk[pu:, py:]]]
    )
    D_ext_e = np.block([[Dp[:nz1, nw1:], np.zeros((nz1, py))], [np.zeros((ky, pu)), Dk[pu:, :py]]])
    D_f_ext = np.block([[Dp[nz1:, :nw1], np.zeros((py, ku))], [np.zeros((pu, nw1)), Dk[:pu, py:]]])
    D_f_e = np.block([[Dp[nz1:, nw1:], np.zeros((py, py))], [np.zeros((pu, pu)), Dk[:pu, :py]]])
    # e = [u1; y2] = Pi f with f = [y1; u2]: u1 = u2, y2 = y1
    Pi = np.block([[np.zeros((pu, py)), np.eye(pu)], [np.eye(py), np.zeros((py, pu))]])
    E = np.eye(pu + py) - Pi @ D_f_e
    smin = np.linalg.svd(E, compute_uv=False).min() if E.size else 1.0
    if smin < WELL_POSED_TOL:
        D22 = Dp[nz1:, nw1:]
        Dk11 = Dk[:pu, :py]
        raise DataError(
            "interconnection is not well posed: I - D22 Dk is singular "
            f"(sigma_min = {smin:.3g}; D22 = {D22.tolist()}, Dk = {Dk11.tolist()}); "
            "make the plant's D22 or the controller's Dk strictly proper, or change its feedthrough"
        )
    Einv_Pi = np.linalg.solve(E, Pi) if E.size else E
    # e = Einv_Pi (C_f x + D_f_ext v)
    Acl = A + B_e @ Einv_Pi @ C_f
    Bcl = B_ext + B_e @ Einv_Pi @ D_f_ext
    Ccl = C_ext + D_ext_e @ Einv_Pi @ C_f
    Dcl = D_ext_ext + D_ext_e @ Einv_Pi @ D_f_ext
    return Acl, Bcl, Ccl, Dcl


def star_product(P: GeneralizedPlant, K: GeneralizedPlant) -> GeneralizedPlant:
    """Redheffer star product ``S(P, K)`` of two partitioned state-space systems.

    ``P: [w1; u1] -> [z1; y1]`` (lower channels last) and ``K: [y1; w2] -> [u1; z2]``
    (upper channels first, connected to ``P``'s lower ones): the result maps
    ``[w1; w2] -> [z1; z2]``::

        S(P, K) = [[F_l(P, K11),                   P12 (I - K11 P22)^{-1} K12],
                   [K21 (I - P22 K11)^{-1} P21,    F_u(K, P22)              ]]

    (Zhou-Doyle-Glover Sec. 10.4).  The partition of ``K`` gives its *lower* channels
    ``(n_u, n_y) = (n(w2), n(z2))``, so that its upper block ``K11`` is ``n(u1) x n(y1)``.

    Parameters
    ----------
    P, K : GeneralizedPlant
        Partitioned systems (zero-size channels allowed).

    Returns
    -------
    GeneralizedPlant
        ``S(P, K)`` with partition ``(n(w2), n(z2))``, state ``[x_P; x_K]``.

    Raises
    ------
    ShapeError
        If the channel sizes do not match.
    DataError
        If the time bases differ or the loop is not well posed.
    """
    Pp = _as_plant(P, None, None, "P")
    Kp = _as_plant(K, None, None, "K")
    tb = require_same_timebase(Pp.sys, Kp.sys, "star_product")
    if (Kp.n_z, Kp.n_w) != (Pp.n_u, Pp.n_y):
        raise ShapeError(
            f"K's upper block must be {Pp.n_u}x{Pp.n_y} (u1 x y1 of P), got {Kp.n_z}x{Kp.n_w}"
        )
    mats = _star_matrices(ss_data(Pp.sys), Pp.n_u, Pp.n_y, ss_data(Kp.sys), ku=Kp.n_u, ky=Kp.n_y)
    return GeneralizedPlant(make_ss(*mats, tb), Kp.n_u, Kp.n_y)


# ---------------------------------------------------------------------------- LFTs
def _frd_lft(
    P: FrequencyResponse, X: FrequencyResponse, n_u: int, n_y: int, lower: bool
) -> FrequencyResponse:
    P.at_grid_of(X)
    p, m = P.shape
    if not (0 < n_u < m and 0 < n_y < p):
        raise ShapeError(f"partition n_u={n_u}, n_y={n_y} does not fit a {p}x{m} response")
    d = P.data
    nz, nw = p - n_y, m - n_u
    if lower:
        A11, A12, A21, A22 = d[:, :nz, :nw], d[:, :nz, nw:], d[:, nz:, :nw], d[:, nz:, nw:]
        want = (n_u, n_y)
        outs, ins = P.outputs[:nz], P.inputs[:nw]
    else:
        A22, A21, A12, A11 = d[:, :nz, :nw], d[:, :nz, nw:], d[:, nz:, :nw], d[:, nz:, nw:]
        want = (nw, nz)
        outs, ins = P.outputs[nz:], P.inputs[nw:]
    if X.shape != want:
        raise ShapeError(
            f"the closing block must be {want[0]}x{want[1]}, got {X.shape[0]}x{X.shape[1]}"
        )
    k = X.data
    # F = A11 + A12 X (I - A22 X)^{-1} A21, computed as A11 + A12 X solve(I - A22 X, A21)
    loop = np.eye(A22.shape[1]) - A22 @ k
    smin = np.linalg.svd(loop, compute_uv=False).min(axis=1)
    bad = np.flatnonzero(smin < WELL_POSED_TOL)
    if bad.size:
        raise DataError(
            f"LFT not well posed at {bad.size} frequencies (I - P22 K singular), first at "
            f"{P.freqs_hz[bad[0]]:.6g} Hz (sigma_min = {smin[bad[0]]:.3g})"
        )
    data = A11 + A12 @ k @ np.linalg.solve(loop, A21)
    return P.with_data(data, outputs=outs, inputs=ins)


def lft_lower(
    P: object, K: object, *, n_u: int | None = None, n_y: int | None = None
) -> control.StateSpace | FrequencyResponse:
    """Lower LFT ``F_l(P, K) = P11 + P12 K (I - P22 K)^{-1} P21`` (thesis eq. (3.5), (3.13)).

    The one lower LFT of the package, for state space and for frequency-response data.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or FrequencyResponse
        Plant with inputs ``[w; u]`` and outputs ``[z; y]``.
    K : control.StateSpace (or TransferFunction, or a gain matrix) or FrequencyResponse
        Controller ``y -> u`` (``n_u x n_y``, for ``u = K y``), same kind and time base as
        ``P``; a static gain takes the plant's time base.
    n_u, n_y : int, optional
        Partition; required unless ``P`` is a :class:`GeneralizedPlant`.

    Returns
    -------
    control.StateSpace or FrequencyResponse
        The closed loop ``w -> z``; in state space its state is ``[x_P; x_K]``.

    Raises
    ------
    ShapeError
        Sizes do not match.
    DataError
        Time bases or grids differ, or the loop is not well posed
        (``det(I - D22 Dk) = 0``, or ``I - P22 K`` singular at a frequency).

    Examples
    --------
    ``P = [[1, 1], [1, -G]]`` with ``G = 1/(s + 1)`` and ``K = 2``: ``F_l = 1 + 2/(1 + 2 G)``,
    at ``s = 0`` it is ``1 + 2/3``.

    >>> import control
    >>> P = GeneralizedPlant(control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [-1.0]],
    ...                                 [[1.0, 1.0], [1.0, 0.0]]), n_u=1, n_y=1)
    >>> cl = lft_lower(P, control.ss([], [], [], [[2.0]]))
    >>> round(float(cl.dcgain()), 12)
    1.666666666667
    """
    if isinstance(P, FrequencyResponse) or isinstance(K, FrequencyResponse):
        if not (isinstance(P, FrequencyResponse) and isinstance(K, FrequencyResponse)):
            raise ShapeError(
                "lft_lower: give both P and K as FrequencyResponse, or both as state space"
            )
        if n_u is None or n_y is None:
            raise ShapeError("lft_lower on FrequencyResponse needs n_u and n_y")
        return _frd_lft(P, K, n_u, n_y, lower=True)
    Pp = _as_plant(P, n_u, n_y, "P")
    Kss = _with_timebase(as_statespace(K, "K"), Pp.timebase)
    if (Kss.noutputs, Kss.ninputs) != (Pp.n_u, Pp.n_y):
        raise ShapeError(
            f"K must be {Pp.n_u}x{Pp.n_y} (n_u x n_y, maps y -> u), "
            f"got {Kss.noutputs}x{Kss.ninputs}"
        )
    return star_product(Pp, GeneralizedPlant(Kss, 0, 0)).sys


def lft_upper(
    P: object, Delta: object, *, n_u: int | None = None, n_y: int | None = None
) -> control.StateSpace | FrequencyResponse:
    """Upper LFT ``F_u(P, Delta) = P22 + P21 Delta (I - P11 Delta)^{-1} P12`` (Fig. 3.4, 3.5).

    ``Delta`` closes the *upper* channels: it maps the first ``n_z`` outputs to the first
    ``n_w`` inputs; the result maps the lower inputs ``u`` to the lower outputs ``y``.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or FrequencyResponse
        Partitioned system.
    Delta : control.StateSpace or FrequencyResponse
        ``n_w x n_z`` perturbation, same kind and time base as ``P`` (a static gain takes the
        plant's time base).
    n_u, n_y : int, optional
        Lower channel sizes; required unless ``P`` is a :class:`GeneralizedPlant`.

    Returns
    -------
    control.StateSpace or FrequencyResponse
        ``u -> y``; in state space its state is ``[x_P; x_Delta]``.

    Raises
    ------
    ShapeError
        Sizes do not match.
    DataError
        Time bases differ or the loop is not well posed.
    """
    if isinstance(P, FrequencyResponse) or isinstance(Delta, FrequencyResponse):
        if not (isinstance(P, FrequencyResponse) and isinstance(Delta, FrequencyResponse)):
            raise ShapeError(
                "lft_upper: give both P and Delta as FrequencyResponse, or both as state space"
            )
        if n_u is None or n_y is None:
            raise ShapeError("lft_upper on FrequencyResponse needs n_u and n_y")
        return _frd_lft(P, Delta, n_u, n_y, lower=False)
    Pp = _as_plant(P, n_u, n_y, "P")
    Dss = _with_timebase(as_statespace(Delta, "Delta"), Pp.timebase)
    if (Dss.noutputs, Dss.ninputs) != (Pp.n_w, Pp.n_z):
        raise ShapeError(
            f"Delta must be {Pp.n_w}x{Pp.n_z} (n_w x n_z, maps z -> w), "
            f"got {Dss.noutputs}x{Dss.ninputs}"
        )
    tb = require_same_timebase(Pp.sys, Dss, "lft_upper")
    # F_u(P, Delta) = S(Delta, P) with Delta as the outer system without own channels
    mats = _star_matrices(ss_data(Dss), Dss.ninputs, Dss.noutputs, ss_data(Pp.sys), ku=Pp.n_u, ky=Pp.n_y)
    A, B, C, D = mats
    # reorder the state to [x_P; x_Delta]
    nd = Dss.nstates
    perm = np.r_[np.arange(nd, A.shape[0]), np.arange(nd)]
    return make_ss(A[np.ix_(perm, perm)], B[perm], C[:, perm], D, tb)


# ---------------------------------------------------------------------------- internal stability
def internal_stability(
    P: object, K: object, *, n_u: int | None = None, n_y: int | None = None, margin: float = 1e-9
) -> StabilityResult:
    """Test internal stability of the interconnection ``F_l(P, K)``.

    The closed-loop state matrix on ``[x_P; x_K]`` contains every mode of ``P`` and ``K``,
    hidden or not; if ``(A, B2, C2)`` is stabilizable and detectable the interconnection is
    internally stable iff this matrix is Hurwitz / Schur (Zhou-Doyle-Glover Lemma 12.2),
    which for the inferential plant (3.12) is Prop. 3.1 / Def. 3.1 of the thesis.

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        Generalized plant.
    K : control.StateSpace
        Controller ``y -> u``.
    n_u, n_y : int, optional
        Partition; required unless ``P`` is a :class:`GeneralizedPlant`.
    margin : float
        Required stability margin (``max Re < -margin`` or ``rho < 1 - margin``).

    Returns
    -------
    StabilityResult
        Poles of the interconnection and the verdict.
    """
    cl = lft_lower(P, K, n_u=n_u, n_y=n_y)
    assert isinstance(cl, control.StateSpace)
    return stability_of_matrix(ss_data(cl)[0], timebase_of(cl), margin=margin)
