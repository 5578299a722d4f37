r"""Coprime factorizations: normalized right/left, and left with a co-inner numerator.

Definitions (thesis Sec. 4.1): ``{M~, N~}`` is a left coprime factorization (LCF) of ``G``
if ``M~`` is square and invertible, ``G = M~^{-1} N~`` and there are stable ``U, V`` with
the Bezout identity ``M~ V + N~ U = I`` (Def. 4.1, 4.2, eq. (4.1)); a right coprime
factorization (RCF) ``G = N M^{-1}`` has ``V M + U N = I``.  A stable ``X`` is co-inner if
``X X~ = I`` on the imaginary axis / unit circle (Def. 4.3); inner if ``X~ X = I``.

One Riccati core for everything
-------------------------------
For ``H = [A, B; C, D]`` (continuous or discrete) and a left factorization with output
injection ``L`` and a constant output scaling ``Z``::

    M = Z [A + L C | L      ; C | I]      N = Z [A + L C | B + L D ; C | D]      (1)

one has ``M^{-1} N = H`` for every ``L`` (Zhou-Doyle-Glover, Thm 5.9), and both are stable
iff ``A + L C`` is.  ``N`` is co-inner iff (dual of the inner lemma, ZDG Lemma 13.29 /
Cor. 21.? for discrete time) its controllability Gramian ``Y`` satisfies ``B~ D~^T + Y C~^T = 0``
and ``D~ D~^T + (C~ Y C~^T) = I`` with ``A~ = A + L C``, ``B~ = B + L D``, ``C~ = Z C``,
``D~ = Z D``.  Eliminating ``L`` gives exactly the *Kalman-filter* Riccati equation of
``x' = A x + B w, y = C x + D w`` (noise of unit intensity entering through ``[B; D]``):

continuous (``R = D D^T > 0``)::

    A Y + Y A^T - (Y C^T + B D^T) R^{-1} (C Y + D B^T) + B B^T = 0
    L = -(Y C^T + B D^T) R^{-1},   Z = R^{-1/2}                                   (2)

discrete (``H~ = D D^T + C Y C^T > 0``)::

    Y = A Y A^T - (A Y C^T + B D^T) H~^{-1} (C Y A^T + D B^T) + B B^T
    L = -(A Y C^T + B D^T) H~^{-1},  Z = H~^{-1/2}                               (3)

with ``Y`` the stabilizing solution.  This is the spectral factorization
``N N~ = I  <=>  M~ M = (H H~)^{-1}`` (``M^{-1} M^{-~} = H H~``) done in state space.

* :func:`coinner_lcf` applies (2)/(3) to ``H`` itself (thesis Sec. 4.3: ``H = [K1 V3, K2 V2, V1]``).
* :func:`normalized_lcf` applies it to ``[G, I]`` (realization ``[A, [B 0]; C, [D I]]``):
  then ``N_aug = [N~, M~]`` is co-inner, i.e. ``N~ N~^~ + M~ M~^~ = I`` (normalized LCF,
  McFarlane-Glover; ZDG Thm 13.37), with ``R = I + D D^T``.
* :func:`normalized_rcf` is the transpose: ``G^T = M~_t^{-1} N~_t``  ->  ``G = N M^{-1}`` with
  ``N = N~_t^T``, ``M = M~_t^T`` and ``F = L_t^T`` (the LQR gain of ``||C x + D u||^2 + ||u||^2``).

Bezout partners (ZDG Thm 5.9, "double coprime factorization"): with ``F`` such that
``A + B F`` is stable, ``V = [A + B F | -L Z^{-1}; C + D F | Z^{-1}]`` and
``U = [A + B F | L Z^{-1}; F | 0]`` satisfy ``M V + N U = I`` for the factors (1).
Imaginary-axis / unit-circle poles of ``H`` (integrators) are allowed: the Riccati equations
only need ``(C, A)`` detectable and the system matrix ``[A - lambda I, B; C, D]`` of full row
rank on the stability boundary.

The Riccati core is :mod:`inferctl.lti.coprime_riccati`; grid checks of the identities
(co-inner, Bezout, factorization residual) are in :mod:`inferctl.lti.coprime_checks`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import AssumptionError, ShapeError
from inferctl.lti.coprime_riccati import filter_riccati, state_feedback
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.realization import minimal_realization
from inferctl.lti.ssops import as_statespace, make_ss, ss_data
from inferctl.lti.timebase import TimeBase, timebase_of

__all__ = [
    "CoprimeResponse",
    "LeftCoprime",
    "RightCoprime",
    "coinner_lcf",
    "normalized_lcf",
    "normalized_rcf",
]

Array = NDArray[np.float64]


# ---------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class CoprimeResponse:
    """Factors of a coprime factorization evaluated on a grid (``U``, ``V`` if available).

    Attributes
    ----------
    N, M : FrequencyResponse
        Numerator and denominator.
    U, V : FrequencyResponse or None
        Bezout partners.
    """

    N: FrequencyResponse
    M: FrequencyResponse
    U: FrequencyResponse | None = None
    V: FrequencyResponse | None = None


@dataclass(frozen=True, eq=False)
class LeftCoprime:
    """Left coprime factorization ``G = M^{-1} N`` (thesis Def. 4.2), ``M V + N U = I`` (4.1).

    Attributes
    ----------
    N, M : control.StateSpace
        Stable numerator (``p x m``) and denominator (``p x p``), same time base as ``G``.
    U, V : control.StateSpace or None
        Stable Bezout partners (``m x p`` and ``p x p``) with ``M V + N U = I``.
    L : ndarray
        Output injection: the state matrix of ``N`` and ``M`` is ``A + L C``.
    Y : ndarray
        Stabilizing solution of the filter Riccati equation (2)/(3) of the module notes.
    Z : ndarray
        Output scaling of (1).
    F : ndarray or None
        State feedback used for the Bezout partners (``A + B F`` stable).
    kind : str
        ``"normalized"`` (``N N~ + M M~ = I``) or ``"coinner"`` (``N N~ = I``).
    """

    N: control.StateSpace
    M: control.StateSpace
    U: control.StateSpace | None
    V: control.StateSpace | None
    L: Array
    Y: Array
    Z: Array
    F: Array | None
    kind: str

    @property
    def timebase(self) -> TimeBase:
        """Time base of the factors."""
        return timebase_of(self.N)

    def response(self, omega_rad_s: ArrayLike) -> CoprimeResponse:
        """Evaluate ``N, M`` (and ``U, V``) on a grid in rad/s (vectorized).

        Parameters
        ----------
        omega_rad_s : array_like
            Grid in rad/s.

        Returns
        -------
        CoprimeResponse
            The factors on the grid.
        """
        return _responses(self, omega_rad_s)


@dataclass(frozen=True, eq=False)
class RightCoprime:
    """Right coprime factorization ``G = N M^{-1}`` (thesis Def. 4.2), ``V M + U N = I``.

    Attributes
    ----------
    N, M : control.StateSpace
        Stable numerator (``p x m``) and denominator (``m x m``).
    U, V : control.StateSpace or None
        Stable Bezout partners (``m x p`` and ``m x m``) with ``V M + U N = I``.
    F : ndarray
        State feedback: the state matrix of ``N`` and ``M`` is ``A + B F``.
    X : ndarray
        Stabilizing solution of the control Riccati equation (the transpose of (2)/(3)).
    L : ndarray or None
        Output injection used for the Bezout partners.
    kind : str
        ``"normalized"`` (``N~ N + M~ M = I``).
    """

    N: control.StateSpace
    M: control.StateSpace
    U: control.StateSpace | None
    V: control.StateSpace | None
    F: Array
    X: Array
    L: Array | None
    kind: str

    @property
    def timebase(self) -> TimeBase:
        """Time base of the factors."""
        return timebase_of(self.N)

    def response(self, omega_rad_s: ArrayLike) -> CoprimeResponse:
        """Evaluate ``N, M`` (and ``U, V``) on a grid in rad/s (vectorized).

        Parameters
        ----------
        omega_rad_s : array_like
            Grid in rad/s.

        Returns
        -------
        CoprimeResponse
            The factors on the grid.
        """
        return _responses(self, omega_rad_s)


def _responses(fact: LeftCoprime | RightCoprime, omega_rad_s: ArrayLike) -> CoprimeResponse:
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)

    def ev(sys: control.StateSpace | None) -> FrequencyResponse | None:
        return None if sys is None else FrequencyResponse.from_system(sys, w)

    N, M = cast(FrequencyResponse, ev(fact.N)), cast(FrequencyResponse, ev(fact.M))
    return CoprimeResponse(N, M, ev(fact.U), ev(fact.V))


def _left_factors(
    A: Array, B: Array, C: Array, D: Array, L: Array, Z: Array, F: Array | None, tb: TimeBase
) -> tuple[control.StateSpace, ...]:
    """Factors (1) of the module notes and, if ``F`` is given, the Bezout partners."""
    p = C.shape[0]
    Al = A + L @ C
    M = make_ss(Al, L, Z @ C, Z, tb)
    N = make_ss(Al, B + L @ D, Z @ C, Z @ D, tb)
    if F is None:
        return N, M, None, None
    Zi = np.linalg.inv(Z)
    Af = A + B @ F
    V = make_ss(Af, -L @ Zi, C + D @ F, Zi, tb)
    U = make_ss(Af, L @ Zi, F, np.zeros((B.shape[1], p)), tb)
    return N, M, U, V


def _transpose(sys: control.StateSpace | None) -> control.StateSpace | None:
    if sys is None:
        return None
    A, B, C, D = ss_data(sys)
    return make_ss(A.T, C.T, B.T, D.T, timebase_of(sys))


# ---------------------------------------------------------------------------- public factorizations
def coinner_lcf(H: object, *, bezout: bool = False, minimal: bool = False) -> LeftCoprime:
    r"""Compute a left coprime factorization ``H = M^{-1} N`` with a co-inner numerator (thesis Def. 4.3).

    Used for the row ``H = [K1 V3, K2 V2, V1]`` of the experimental controller scaled by the
    weights (thesis Sec. 4.3, eq. (4.6)-(4.8)), so that ``N`` drops out of the criterion
    (4.7).  ``N N~ = I`` on the imaginary axis / unit circle; ``M`` is stable with stable
    inverse zeros at the poles of ``H``, but not normalized.  Implemented by the filter
    Riccati equation (2) (continuous) or (3) (discrete) of the module notes, i.e. a state-space
    spectral factorization ``M~ M = (H H~)^{-1}``.

    Parameters
    ----------
    H : control.StateSpace or control.TransferFunction
        ``p x m`` system with ``p <= m`` (stable or not; integrators allowed), continuous or
        discrete.  In continuous time its feedthrough must have full row rank.
    bezout : bool
        Also compute ``U, V`` with ``M V + N U = I`` (Def. 4.1).
    minimal : bool
        First remove uncontrollable/unobservable states (e.g. when ``H`` was assembled by
        stacking copies of the same controller).

    Returns
    -------
    LeftCoprime
        ``kind="coinner"``.

    Raises
    ------
    AssumptionError
        ``"rank D"`` (continuous ``D`` not of full row rank), ``"stabilizable"`` /
        ``"detectable"`` (a hidden unstable mode), ``"imaginary-axis zeros"`` (``H H~`` loses
        rank on the stability boundary).

    Examples
    --------
    ``H = [1/(s + 1), 1]``: ``N`` is co-inner, ``M^{-1} N = H``.

    >>> import control, numpy as np
    >>> from inferctl.lti.coprime_checks import factorization_residual, is_coinner
    >>> H = control.ss([[-1.0]], [[1.0, 0.0]], [[1.0]], [[0.0, 1.0]])
    >>> fac = coinner_lcf(H)
    >>> w = np.logspace(-2, 2, 50)
    >>> bool(is_coinner(fac.N, w)), bool(factorization_residual(fac, H, w))
    (True, True)
    """
    ss = as_statespace(H, "H")
    if minimal:
        ss = minimal_realization(ss)
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    if C.shape[0] > B.shape[1]:
        raise ShapeError(
            f"a co-inner numerator needs p <= m; H is {C.shape[0]}x{B.shape[1]} (outputs x inputs)"
        )
    Y, L, Z = filter_riccati(A, B, C, D, tb)
    F = state_feedback(A, B, C, D, tb) if bezout else None
    N, M, U, V = _left_factors(A, B, C, D, L, Z, F, tb)
    return LeftCoprime(N, M, U, V, L, Y, Z, F, "coinner")


def normalized_lcf(G: object, *, bezout: bool = False) -> LeftCoprime:
    r"""Compute the normalized left coprime factorization ``G = M~^{-1} N~``, ``N~ N~^~ + M~ M~^~ = I``.

    McFarlane-Glover / Zhou-Doyle-Glover Thm 13.37 (continuous) and its discrete-time
    counterpart: the filter Riccati equation (2)/(3) of the module notes applied to ``[G, I]``,
    i.e. ``R~ = I + D D^T``, so that ``[N~ M~]`` is co-inner.  These are the factors of thesis
    eq. (3.6) (there written ``{N~, D~}``).

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Continuous or discrete; poles on the imaginary axis / unit circle allowed, but the
        realization must be stabilizable and detectable.
    bezout : bool
        Also compute ``U, V`` with ``M~ V + N~ U = I`` (Def. 4.1).

    Returns
    -------
    LeftCoprime
        ``kind="normalized"``.

    Examples
    --------
    ``[N M]`` is co-inner: ``|N|^2 + |M|^2 = 1`` on the axis, here for ``G = 1/s``.

    >>> import control, numpy as np
    >>> from inferctl.lti.coprime_checks import is_coinner
    >>> f = normalized_lcf(control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]]))
    >>> NM = control.ss(f.N.A, np.hstack([f.N.B, f.M.B]), f.N.C, np.hstack([f.N.D, f.M.D]))
    >>> bool(is_coinner(NM, np.logspace(-2, 2, 40)))
    True
    """
    ss = as_statespace(G, "G")
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    p = C.shape[0]
    Bw = np.hstack([B, np.zeros((A.shape[0], p))])
    Dw = np.hstack([D, np.eye(p)])
    Y, L, Z = filter_riccati(A, Bw, C, Dw, tb)
    F = state_feedback(A, B, C, D, tb) if bezout else None
    N, M, U, V = _left_factors(A, B, C, D, L, Z, F, tb)
    return LeftCoprime(N, M, U, V, L, Y, Z, F, "normalized")


def normalized_rcf(G: object, *, bezout: bool = False) -> RightCoprime:
    r"""Compute the normalized right coprime factorization ``G = N M^{-1}``, ``N~ N + M~ M = I``.

    Zhou-Doyle-Glover Thm 13.37: ``M = [A + B F | B R^{-1/2}; F | R^{-1/2}]``,
    ``N = [A + B F | B R^{-1/2}; C + D F | D R^{-1/2}]`` with ``R = I + D^T D`` and ``F`` from
    the control Riccati equation (in discrete time ``R`` becomes ``I + D^T D + B^T X B``).
    Computed as the transpose of :func:`normalized_lcf` of ``G^T``.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Continuous or discrete; poles on the stability boundary allowed.
    bezout : bool
        Also compute ``U, V`` with ``V M + U N = I`` (Def. 4.1).

    Returns
    -------
    RightCoprime
        ``kind="normalized"``.

    Examples
    --------
    >>> import control, numpy as np
    >>> from inferctl.lti.coprime_checks import factorization_residual
    >>> G = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])  # unstable 1/(s - 1)
    >>> f = normalized_rcf(G, bezout=True)
    >>> bool(factorization_residual(f, G, np.logspace(-2, 2, 40)))
    True
    """
    ss = as_statespace(G, "G")
    try:
        left = normalized_lcf(_transpose(ss), bezout=bezout)
    except AssumptionError as exc:  # the transpose swaps controllability and observability
        swap = {"stabilizable": "detectable", "detectable": "stabilizable"}
        if exc.condition not in swap:
            raise
        cond = swap[exc.condition]
        msg = str(exc).split("] ", 1)[-1].replace(f"({exc.condition} fails)", f"({cond} fails)")
        raise AssumptionError(cond, msg) from exc
    N, M = (
        cast(control.StateSpace, _transpose(left.N)),
        cast(control.StateSpace, _transpose(left.M)),
    )
    return RightCoprime(
        N,
        M,
        _transpose(left.U),
        _transpose(left.V),
        left.L.T,
        left.Y,
        None if left.F is None else left.F.T,
        "normalized",
    )
