"""Static DC prefilter on the reference column of an inferential controller (Sec. 4.5.2, eq. 3.13).

The nine-block criterion (3.14) does not force static tracking of ``z``: at DC the ``r_z``
column of (3.13) is ``[beta2 beta1 (rho - 1); beta1 rho; 0]`` with ``rho = K1(0)/K2(0)``
(for ``Gz(0) = Gy(0)``), whose norm is least at ``rho = beta2^2 / (1 + beta2^2)`` (0.61 for
beta2 = 1.25), and the H-infinity optimum, whose peak lies elsewhere, leaves ``rho`` free.
The thesis asks for tracking below the bandwidth (Sec. 4.5.2: ``Tr`` is one there), so the
pipeline also grades ``K9_NP_dc = [c K1, K2]`` with ``c = 1 / T_{r_z z}(0)``.
"""

from __future__ import annotations

from typing import cast

import control
import numpy as np

from inferctl.design.criteria import closed_loop_rz
from inferctl.lti.timebase import Continuous, timebase_of

__all__ = ["dc_prefilter", "scale_reference"]


def dc_prefilter(G: control.StateSpace, K9: control.StateSpace) -> float:
    """Return the static gain ``c`` on ``K1`` that makes the model's DC gain ``r_z -> z`` one.

    Parameters
    ----------
    G : control.StateSpace
        Model ``u -> [z, y]`` (continuous or discrete).
    K9 : control.StateSpace
        Inferential controller ``[K1 K2]`` (inputs ``[r_z, e_y]``) in ``G``'s time base.

    Returns
    -------
    float
        ``1 / Re T_{r_z z}(0)``, or 1 if that DC gain is (numerically) zero.

    Examples
    --------
    >>> import control
    >>> G = control.ss([[-1.0]], [[1.0]], [[1.0], [1.0]], [[0.0], [0.0]])   # Gz = Gy = 1/(s+1)
    >>> K = control.ss([], [], [], [[1.0, 1.0]])                          # K1 = K2 = 1
    >>> dc_prefilter(G, K)                                               # T(0) = 1/2
    2.0
    """
    cl = cast(control.StateSpace, closed_loop_rz(G, K9))  # a model G gives a state-space loop
    tb = timebase_of(cl)
    dc = complex(np.asarray(cl(tb.point(0.0) if not isinstance(tb, Continuous) else 0.0))[0, 0])
    return float(1.0 / dc.real) if abs(dc.real) > 1e-12 else 1.0


def scale_reference(K: control.StateSpace, c: float) -> control.StateSpace:
    """Return ``[c K1, K2]``: the inferential controller with its reference column scaled.

    Parameters
    ----------
    K : control.StateSpace
        Controller with inputs ``[r_z, e_y]``.
    c : float
        Static gain (e.g. from :func:`dc_prefilter`).

    Returns
    -------
    control.StateSpace
        Same states and labels, ``B`` and ``D`` columns of ``r_z`` multiplied by ``c``.
    """
    S = np.diag([c, 1.0])
    return control.ss(K.A, np.asarray(K.B) @ S, K.C, np.asarray(K.D) @ S, K.dt,
                      inputs=K.input_labels, outputs=K.output_labels)
