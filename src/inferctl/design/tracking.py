"""The tracking inferential criterion: static tracking of ``z`` forced by the synthesis itself.

The thesis's nine-block criterion (eq. 3.13-3.14) does not force ``z`` to track ``r_z`` at DC
(see :mod:`inferctl.design.prefilter` and ``docs/tracking.md``).  The tracking criterion changes
two things in the ``r_z`` column of (3.13) and nothing else:

* the ``y`` row penalizes ``y - kappa Tr r_z`` instead of ``y`` (a reference model for ``y``:
  the ``y`` that goes with ``z = Tr r_z`` when ``Gy/Gz`` is its static value
  ``kappa = Gy(0)/Gz(0)``);
* ``r_z`` enters through a stable low-frequency weight ``W_r(s) = (s + w_c)/(s + w_c/g0)``
  (DC gain ``g0``, one above ``w_c = 2 pi f_c``) that models the reference's low-frequency
  content; the controller measures the weighted reference, i.e. it acts on the real ``r_z``.

At DC (``K2`` carries ``W1``'s integrator, so ``S(0) = 0``) the column becomes
``beta1 g0 (rho - kappa) [alpha beta2 Gz(0)/Gy(0); 1; 0]`` with ``rho = K1(0)/K2(0)``: a
controller with criterion value ``J`` has
``|rho/kappa - 1| <= J / (beta1 g0 sqrt(alpha^2 beta2^2 + kappa^2))``, and the static gain
``r_z -> z``, ``rho Gz(0)/Gy(0) = rho/kappa``, is one to within that bound, for any plant with
``Gz(0), Gy(0) != 0``.  With the defaults (``g0 = 1000``) and ``J ~ 7`` that is 0.35 %.
Above ``f_c`` and ``Tr``'s bandwidth the criterion is the thesis's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control
import numpy as np
from numpy.typing import NDArray

from inferctl._checks import as_positive_float
from inferctl.errors import DataError
from inferctl.lti.frd import FrequencyResponse

__all__ = [
    "TrackingSpec",
    "dc_ratio",
    "kappa_from_frf",
    "low_frequency_grid_rad_s",
    "measurement_transform",
    "tracking_error_bound",
]


@dataclass(frozen=True)
class TrackingSpec:
    """Parameters of the tracking criterion (module docstring, ``docs/tracking.md``).

    Attributes
    ----------
    corner_hz : float
        Corner ``f_c`` (Hz) of the reference weight ``W_r``: above it ``|W_r| -> 1``.
    dc_gain : float
        DC gain ``g0`` of ``W_r`` (> 1); the static tracking error is bounded by
        :func:`tracking_error_bound`.
    kappa : float or None
        Static ratio ``Gy(0)/Gz(0)`` of the design model (the ``y`` reference model's gain);
        ``None`` lets the state-space builders take it from the model they are given
        (:func:`dc_ratio`).  Criteria on frequency-response data need it set.
    """

    corner_hz: float = 5.0
    dc_gain: float = 1000.0
    kappa: float | None = None

    def __post_init__(self) -> None:
        as_positive_float(self.corner_hz, "tracking corner_hz")
        g0 = as_positive_float(self.dc_gain, "tracking dc_gain")
        if g0 <= 1.0:
            raise DataError(f"tracking dc_gain must be above 1, got {g0}")
        if self.kappa is not None and (not math.isfinite(self.kappa) or self.kappa == 0.0):
            raise DataError(f"tracking kappa = Gy(0)/Gz(0) must be finite and nonzero, got {self.kappa}")

    def with_kappa(self, kappa: float) -> TrackingSpec:
        """Return the same spec with ``kappa`` fixed (e.g. from :func:`dc_ratio` of the model)."""
        return replace(self, kappa=float(kappa))

    def wr_continuous(self) -> control.StateSpace:
        """Return ``W_r(s) = (s + w_c)/(s + w_c/g0)``, ``w_c = 2 pi corner_hz`` (rad/s inside)."""
        wc = 2.0 * math.pi * self.corner_hz
        p = wc / self.dc_gain
        # (s + wc)/(s + p) = 1 + (wc - p)/(s + p)
        return control.ss([[-p]], [[1.0]], [[wc - p]], [[1.0]])

    def wr_freqresp_continuous(self, omega_rad_s: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Exact continuous ``W_r(j omega)`` on a grid in rad/s."""
        wc = 2.0 * math.pi * self.corner_hz
        s = 1j * np.asarray(omega_rad_s, dtype=float)
        return (s + wc) / (s + wc / self.dc_gain)


def measurement_transform(spec: TrackingSpec, kappa: float) -> control.StateSpace:
    """Return the synthesis' measurement map ``[r_m, e_y] -> [H r_m, kappa r_m + e_y]`` (continuous).

    ``H(s) = (s + w_c/g0)/(s + w_c)`` is a high-pass at the spec's corner with ``H(0) = 1/g0``
    (a zero exactly at DC would put a zero of ``P21`` on the imaginary axis, which the Riccati
    solution of the synthesis does not admit).  A controller ``[K_a K_b]`` synthesized on these
    measurements is ``[K_a H + kappa K_b, K_b]`` on the standard ones, whose DC ratio is
    ``kappa + K_a(0)/(g0 K_b(0))``: static tracking by the parametrization, to ``1/g0`` times
    ``|K_a/K_b|`` at DC, whatever the criterion value (docs/tracking.md).

    Parameters
    ----------
    spec : TrackingSpec
        Its ``corner_hz`` sets the high-pass.
    kappa : float
        ``Gy(0)/Gz(0)``.

    Returns
    -------
    control.StateSpace
        2x2, one state; ``D = [[1, 0], [kappa, 1]]`` is invertible, so the transformed plant
        keeps a full-rank ``D21``.
    """
    wc = 2.0 * math.pi * spec.corner_hz
    # H = 1 - wc (1 - 1/g0)/(s + wc)
    c = -wc * (1.0 - 1.0 / spec.dc_gain)
    return control.ss([[-wc]], [[1.0, 0.0]], [[c], [0.0]], [[1.0, 0.0], [kappa, 1.0]])


def dc_ratio(G: control.LTI, *, omega0_rad_s: float = 1e-4) -> float:
    """Return ``kappa = Gy(0)/Gz(0)`` of a 2x1 model ``[Gz; Gy]``.

    Evaluated at ``omega0_rad_s`` (continuous ``s = j omega0``, discrete ``z = exp(j omega0 Ts)``)
    so that a free-floating plant (poles at DC in both channels) gives the finite limit.

    Parameters
    ----------
    G : control.LTI
        ``[Gz; Gy]`` (2x1), continuous or discrete.
    omega0_rad_s : float
        Evaluation frequency in rad/s (near DC).

    Returns
    -------
    float
        The real part of ``Gy/Gz`` there.

    Raises
    ------
    DataError
        If ``Gz(0)`` or ``Gy(0)`` is (numerically) zero, or the ratio is not real at DC.
    """
    dt = getattr(G, "dt", 0)
    pt = np.exp(1j * omega0_rad_s * dt) if dt not in (0, None) else 1j * omega0_rad_s
    g = np.asarray(G(pt)).reshape(-1)
    if g.size != 2:
        raise DataError(f"dc_ratio needs the 2x1 model [Gz; Gy], got {g.size} outputs")
    gz, gy = complex(g[0]), complex(g[1])
    scale = max(abs(gz), abs(gy))
    if not np.isfinite(scale) or min(abs(gz), abs(gy)) <= 1e-9 * scale:
        raise DataError(f"the tracking criterion needs Gz(0), Gy(0) != 0, got Gz = {gz:.3g}, Gy = {gy:.3g}")
    r = gy / gz
    if abs(r.imag) > 1e-3 * abs(r):
        raise DataError(f"Gy/Gz is not real near DC ({r:.4g}); is the model's DC gain defined?")
    return float(r.real)


def kappa_from_frf(plant: FrequencyResponse) -> float:
    """``kappa = Gy(0)/Gz(0)`` from a measured 2x1 FRF ``[Gz; Gy]``: the two lowest lines.

    Below the first mode the ratio of two real rational responses is even in ``omega`` to first
    order, ``r(omega) = kappa + c omega^2 + O(omega^4)``; the two lowest positive lines ``w1 < w2``
    give ``kappa = (w2^2 r1 - w1^2 r2)/(w2^2 - w1^2)`` (real parts).  On the twin (lines at 1 and
    2 Hz, suspension at 4.55 Hz) this is the exact DC ratio to 1e-5; the ratio at 1 Hz alone is
    0.15 % off (docs/tracking.md).

    Parameters
    ----------
    plant : FrequencyResponse
        Outputs ``[z, y]`` (in that order), one input.

    Returns
    -------
    float
        ``kappa``.

    Raises
    ------
    DataError
        Fewer than two positive lines, or a zero response.
    """
    if plant.shape != (2, 1):
        raise DataError(f"kappa_from_frf needs the 2x1 FRF [Gz; Gy], got shape {plant.shape}")
    om = plant.omega_rad_s
    idx = np.flatnonzero(om > 0)
    if idx.size < 2:
        raise DataError("kappa_from_frf needs at least two positive frequency lines")
    i1, i2 = idx[np.argsort(om[idx])[:2]]
    gz, gy = plant.data[[i1, i2], 0, 0], plant.data[[i1, i2], 1, 0]
    if np.any(np.abs(gz) == 0) or np.any(np.abs(gy) == 0):
        raise DataError("kappa_from_frf: Gz or Gy is zero at the lowest lines")
    r = (gy / gz).real
    w1, w2 = om[i1] ** 2, om[i2] ** 2
    return float((w2 * r[0] - w1 * r[1]) / (w2 - w1))


def low_frequency_grid_rad_s(spec: TrackingSpec | None, below_hz: float, n: int = 6) -> NDArray[np.float64]:
    """Points below an analysis grid's start where the tracking criterion can peak (rad/s).

    ``|W_r|`` grows from 1 above ``corner_hz`` to ``dc_gain`` below ``corner_hz/dc_gain``, so a
    controller that does not track has its tracking-criterion peak near DC, below a grid that
    starts at 0.1-0.5 Hz.  Returns ``n`` log-spaced points from a decade below the weight's pole
    up to (not including) ``below_hz``; none for the thesis criterion.

    Parameters
    ----------
    spec : TrackingSpec or None
        The criterion (``None``: the thesis's).
    below_hz : float
        Start of the grid the points are added to (Hz).
    n : int
        Number of points.

    Returns
    -------
    ndarray
        Frequencies in rad/s (empty for the thesis criterion).
    """
    if spec is None:
        return np.zeros(0)
    lo_hz = min(spec.corner_hz / spec.dc_gain / 10.0, below_hz / 10.0)
    return 2.0 * math.pi * np.geomspace(lo_hz, below_hz, n + 1)[:-1]


def tracking_error_bound(J: float, spec: TrackingSpec, alpha: float, beta1: float, beta2: float) -> float:
    """Bound on ``|z(inf)/r_z - 1|`` of a controller with tracking-criterion value ``J``.

    ``J / (beta1 g0 sqrt(alpha^2 beta2^2 + kappa^2))`` (module docstring; ``docs/tracking.md``),
    on the design model.

    Parameters
    ----------
    J : float
        Tracking-criterion value ``||W F_l(P9t, K_s) V_t||_inf``.
    spec : TrackingSpec
        With ``kappa`` set.
    alpha, beta1, beta2 : float
        The weights of (3.14), (4.20).

    Returns
    -------
    float
        The bound (relative static error of ``z``).
    """
    if spec.kappa is None:
        raise DataError("tracking_error_bound needs spec.kappa")
    return float(J / (beta1 * spec.dc_gain * math.hypot(alpha * beta2, spec.kappa)))
