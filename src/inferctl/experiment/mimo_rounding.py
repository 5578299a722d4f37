"""Noise-free channels of a MIMO FRF estimate: rounding-level variances set to zero (issue 20 wiring).

An input without feedback (``a2`` of the over-actuated loop: ``u_a2 = r_a2``) has a closed-loop
row ``u_a2 <- r_u`` that is noise free: its period-to-period scatter is floating-point rounding
of the period DFTs, about ``1e-17`` of the entry (measured on the twin: std ``7e-18`` for entries
of size 1 with 10 periods; exactly 0 with 4).  A covariance-weighted fit
(``weighting="covariance"`` of :func:`~inferctl.identify.mimo_fit.fit_mimo_control_relevant`)
treats an exact zero as noise free (the weight of the most precise entry) but would weight a
rounding-level std by ``1e17``, which stops Lawson's iteration at once ("exact") with a poor
model; the zero entries of such a row (``u_a2 <- r_a1``, zero up to rounding) are the most
precise of all.  :func:`drop_rounding_noise` sets the variance (and the covariances) of every
entry whose std is below ``rtol`` times the largest entry of its output row on that line to
exactly zero, so both cases are the same.  ``rtol =
1e-12`` is far below any measured noise (the next smallest relative std on the twin is ~1e-6)
and far above the rounding of float64 DFTs of a few thousand samples (~1e-15).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inferctl._checks import as_positive_float
from inferctl.experiment.mimo_frf import MimoClosedLoopFRF, plant_from_mimo_closed_loop
from inferctl.lti.frd import FrequencyResponse

__all__ = ["drop_rounding_noise"]


def drop_rounding_noise(frf: MimoClosedLoopFRF, rtol: float = 1e-12) -> MimoClosedLoopFRF:
    """Return the estimate with rounding-level variances of the closed loop set to zero.

    Parameters
    ----------
    frf : MimoClosedLoopFRF
        The estimate (closed loop with covariance).
    rtol : float
        An entry is noise free when its std is at most ``rtol`` times the largest ``|T|`` of its
        output row on that line (module docstring).

    Returns
    -------
    MimoClosedLoopFRF
        The same estimate when no entry is that precise (the object itself); otherwise with the
        covariance rows and columns of those entries zero and the plant's covariance propagated
        again (:func:`~inferctl.experiment.mimo_frf.plant_from_mimo_closed_loop`).

    Examples
    --------
    >>> import numpy as np
    >>> from inferctl.lti.timebase import Discrete
    >>> T = np.ones((1, 2, 1), complex)
    >>> cov = np.diag([1e-6, 1e-40]).astype(complex)[None]
    >>> cl = FrequencyResponse(np.array([1.0]), T, ("y", "u"), ("r_u",), Discrete(1e-3), cov)
    >>> r = MimoClosedLoopFRF(cl, cl, np.ones((1, 1, 1), complex), 4, 1, ())
    >>> drop_rounding_noise(r, 1e-12).closed_loop.covariance[0].real.tolist()
    [[1e-06, 0.0], [0.0, 0.0]]
    """
    tol = as_positive_float(rtol, "rtol")
    cl = frf.closed_loop
    if cl.covariance is None:
        return frf
    n_in = cl.data.shape[2]
    std = cl.std().reshape(cl.n_freq, -1)
    # the scale of an entry is the largest entry of its output row on that line: the zero
    # entries of a noise-free row (u_a2 <- r_a1 = 0 up to rounding) are noise free too
    row = np.max(np.abs(cl.data), axis=2, keepdims=True)
    mag = np.broadcast_to(row, cl.data.shape).reshape(cl.n_freq, -1)
    quiet = (std <= tol * mag) & (std > 0)
    if not np.any(quiet):
        return frf
    keep = (~quiet).astype(float)
    cov = cl.covariance * keep[:, :, None] * keep[:, None, :]
    cl2 = FrequencyResponse(cl.omega_rad_s, cl.data, cl.outputs, cl.inputs, cl.timebase, cov)
    return dataclasses.replace(frf, closed_loop=cl2, plant=plant_from_mimo_closed_loop(cl2, n_in))
