"""Closed-loop simulation kernel of the digital twin (numba, with a pure-Python fallback).

The plant state is modal: ``x[i] = (q_i, dq_i/dt)`` per mode, propagated with the
exact zero-order-hold discretization of each ``2x2`` modal block, so a step costs
a few flops per mode.  The controller is a dense discrete-time state space put in
real Schur form by the caller (upper quasi-triangular ``Ac``), so only the upper
Hessenberg part of ``Ac`` is touched.  The weak nonlinearity (a hardening cubic
spring between the beam and a secondary mass, whose added stiffness saturates) is
integrated with ``n_sub`` sub-steps per sample: the linear part of each sub-step is
exact, the nonlinear force enters with a Heun predictor-corrector (mean of its
start and predicted end values), which avoids the energy injection of a plain
force hold (a held stiffness acts as negative damping).

The same function body runs compiled (``@njit(cache=True)``) or, if numba cannot
be imported, as plain Python (slow, correct); :data:`HAVE_NUMBA` says which.
``fastmath`` lets the compiler vectorize the modal sums; it only reassociates
floating-point sums (results agree with the Python loop to ~1e-15 relative).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["loop_py"]

try:
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def njit(*_args: object, **_kwargs: object) -> Callable:  # type: ignore[no-redef]
        """Stand-in decorator: return the function unchanged."""

        def wrap(f: Callable) -> Callable:
            return f

        return wrap


def loop_py(
    x: NDArray[np.float64],
    xc: NDArray[np.float64],
    dbuf: NDArray[np.float64],
    k0: int,
    k1: int,
    Ad: NDArray[np.float64],
    Bu: NDArray[np.float64],
    Cs: NDArray[np.float64],
    Ac: NDArray[np.float64],
    Bc: NDArray[np.float64],
    Cc: NDArray[np.float64],
    Dc: NDArray[np.float64],
    r_z: NDArray[np.float64],
    r_y: NDArray[np.float64],
    r_u: NDArray[np.float64],
    noise: NDArray[np.float64],
    quant_m: float,
    n_sub: int,
    n_nl: int,
    Ad_s: NDArray[np.float64],
    Bu_s: NDArray[np.float64],
    Bf_s: NDArray[np.float64],
    c_nl: NDArray[np.float64],
    k3: float,
    k3_cap: float,
    u_out: NDArray[np.float64],
    sens_out: NDArray[np.float64],
    sens_free: NDArray[np.float64],
    xc_tmp: NDArray[np.float64],
) -> None:
    """Simulate samples ``k0 <= k < k1`` of the closed loop in place.

    Parameters
    ----------
    x : (n_modes, 2) modal plant state at sample ``k0`` (updated).
    xc : (n_c,) controller state (updated).
    dbuf : (n_delay,) computational-delay buffer of past plant inputs (updated).
    Ad, Bu : (n_modes, 2, 2), (n_modes, 2) one-sample ZOH discretization, input ``u``.
    Cs : (3, n_modes) sensor rows on the modal displacements ``q``.
    Ac, Bc, Cc, Dc : controller, inputs ``[r_z, e_y]``; ``Ac`` upper quasi-triangular.
    r_z, r_y, r_u : (n,) references and input disturbance.
    noise : (n, 3) additive sensor noise in m.
    quant_m : sensor quantization step in m (0: none).
    n_sub : number of sub-steps for the nonlinearity (0: linear, use ``Ad``/``Bu``).
    n_nl : the nonlinear force acts on (and is computed from) modes ``0..n_nl-1``
        only (modes are sorted by frequency); higher modes take one exact step.
    Ad_s, Bu_s, Bf_s : sub-step discretization (input ``u`` and cubic-spring force).
    c_nl : (n_modes,) relative displacement of the cubic spring on ``q``.
    k3 : cubic stiffness in N/m^3 (force ``-k3 d^3 / (1 + k3 d^2 / k3_cap)``).
    k3_cap : bound on the added secant stiffness in N/m (keeps the explicit force
        hold stable at any amplitude).
    u_out, sens_out, sens_free : outputs (plant input, measured and noise-free sensors).
    xc_tmp : (n_c,) work array.
    """
    nm = x.shape[0]
    nc = xc.shape[0]
    nd = dbuf.shape[0]
    for k in range(k0, k1):
        # --- sample the sensors (noise + quantization)
        for s in range(3):
            v = 0.0
            for i in range(nm):
                v += Cs[s, i] * x[i, 0]
            sens_free[k, s] = v
            mv = v + noise[k, s]
            if quant_m > 0.0:
                mv = quant_m * math.floor(mv / quant_m + 0.5)
            sens_out[k, s] = mv
        y_meas = 0.5 * (sens_out[k, 0] + sens_out[k, 2])
        e_y = r_y[k] - y_meas
        w0 = r_z[k]
        # --- controller output and state update
        uc = Dc[0] * w0 + Dc[1] * e_y
        for j in range(nc):
            uc += Cc[j] * xc[j]
        for i in range(nc):
            acc = Bc[i, 0] * w0 + Bc[i, 1] * e_y
            j0 = i - 1 if i > 0 else 0
            for j in range(j0, nc):
                acc += Ac[i, j] * xc[j]
            xc_tmp[i] = acc
        for i in range(nc):
            xc[i] = xc_tmp[i]
        u = uc + r_u[k]
        u_out[k] = u
        # --- computational delay
        if nd > 0:
            ua = dbuf[0]
            for j in range(nd - 1):
                dbuf[j] = dbuf[j + 1]
            dbuf[nd - 1] = u
        else:
            ua = u
        # --- plant over one sample (ZOH)
        if n_sub <= 0:
            for i in range(nm):
                q = x[i, 0]
                dq = x[i, 1]
                x[i, 0] = Ad[i, 0, 0] * q + Ad[i, 0, 1] * dq + Bu[i, 0] * ua
                x[i, 1] = Ad[i, 1, 0] * q + Ad[i, 1, 1] * dq + Bu[i, 1] * ua
        else:
            for i in range(n_nl, nm):
                q = x[i, 0]
                dq = x[i, 1]
                x[i, 0] = Ad[i, 0, 0] * q + Ad[i, 0, 1] * dq + Bu[i, 0] * ua
                x[i, 1] = Ad[i, 1, 0] * q + Ad[i, 1, 1] * dq + Bu[i, 1] * ua
            for _ in range(n_sub):
                d = 0.0
                for i in range(n_nl):
                    d += c_nl[i] * x[i, 0]
                f = -k3 * d * d * d / (1.0 + k3 * d * d / k3_cap)
                # predictor: exact linear step with the force held at its start value
                d1 = 0.0
                for i in range(n_nl):
                    q = x[i, 0]
                    dq = x[i, 1]
                    x[i, 0] = Ad_s[i, 0, 0] * q + Ad_s[i, 0, 1] * dq + Bu_s[i, 0] * ua + Bf_s[i, 0] * f
                    x[i, 1] = Ad_s[i, 1, 0] * q + Ad_s[i, 1, 1] * dq + Bu_s[i, 1] * ua + Bf_s[i, 1] * f
                    d1 += c_nl[i] * x[i, 0]
                # corrector (Heun): use the mean of the start and end forces
                f1 = -k3 * d1 * d1 * d1 / (1.0 + k3 * d1 * d1 / k3_cap)
                df = 0.5 * (f1 - f)
                for i in range(n_nl):
                    x[i, 0] += Bf_s[i, 0] * df
                    x[i, 1] += Bf_s[i, 1] * df


loop_nb = njit(cache=True, fastmath=True, nogil=True)(loop_py) if HAVE_NUMBA else loop_py
"""Compiled kernel (same signature as :func:`loop_py`)."""
