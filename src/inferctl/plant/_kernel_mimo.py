"""Closed-loop simulation kernel of the twin for ``m`` inputs and ``p`` measured outputs.

The same physics as :mod:`inferctl.plant._kernel` (exact ZOH step of every modal block, the
bracket's cubic spring with Heun sub-steps on the modes up to ``n_nl``, sensor noise and
quantization, a computational delay of ``nd`` samples per input), for a selection of channels
(:class:`~inferctl.plant.channels.Channels`): the plant input ``u`` (m) enters the modal blocks
through the columns ``Bu[:, :, j]``, the measured outputs are ``y = Cy s_meas`` (p rows over
the sampled sensors), and the controller (dense state space, ``m`` outputs) reads
``w = [r_z; e_y]`` with ``e_y = r_y - y``.  The SISO run keeps its own kernel (its numbers stay
bit-identical); this one is only used for a :class:`~inferctl.plant.twin_channels.ChannelTwin`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from inferctl.plant._kernel import njit

__all__ = ["loop_mimo_py"]


def loop_mimo_py(
    x: NDArray[np.float64], xc: NDArray[np.float64], dbuf: NDArray[np.float64], k0: int, k1: int,
    Ad: NDArray[np.float64], Bu: NDArray[np.float64], Cs: NDArray[np.float64],
    Cy: NDArray[np.float64], Cp: NDArray[np.float64],
    Ac: NDArray[np.float64], Bc: NDArray[np.float64], Cc: NDArray[np.float64],
    Dc: NDArray[np.float64], r_z: NDArray[np.float64], r_y: NDArray[np.float64],
    r_u: NDArray[np.float64], noise: NDArray[np.float64], quant_m: float, n_sub: int, n_nl: int,
    Ad_s: NDArray[np.float64], Bu_s: NDArray[np.float64], Bf_s: NDArray[np.float64],
    c_nl: NDArray[np.float64], k3: float, k3_cap: float, u_out: NDArray[np.float64],
    y_out: NDArray[np.float64], sens_out: NDArray[np.float64], sens_free: NDArray[np.float64],
    pt_out: NDArray[np.float64], w: NDArray[np.float64], xc_tmp: NDArray[np.float64],
    ua: NDArray[np.float64],
) -> None:
    """Simulate samples ``k0 <= k < k1`` of the MIMO closed loop in place.

    Parameters
    ----------
    x : (n_modes, 2) modal state; xc : (n_c,) controller state; dbuf : (nd, m) delay buffer.
    Ad, Bu : (n_modes, 2, 2), (n_modes, 2, m) one-sample ZOH discretization.
    Cs : (3, n_modes) sensor rows; Cy : (p, 3) measured outputs on the sensors;
    Cp : (n_pt, n_modes) point-motion rows (noise-free performance variables).
    Ac, Bc, Cc, Dc : controller, inputs ``[r_z (q); e_y (p)]``, outputs ``u_c`` (m).
    r_z, r_y, r_u : (n, q), (n, p), (n, m) references and input excitation.
    noise : (n, 3) sensor noise in m; quant_m : quantization step in m (0: none).
    n_sub, n_nl, Ad_s, Bu_s, Bf_s, c_nl, k3, k3_cap : the bracket nonlinearity, as in
        :func:`inferctl.plant._kernel.loop_py` (``Bu_s`` of shape (n_modes, 2, m)).
    u_out, y_out, sens_out, sens_free, pt_out : outputs.
    w, xc_tmp, ua : work arrays of sizes q + p, n_c, m.
    """
    nm = x.shape[0]
    nc = xc.shape[0]
    nd = dbuf.shape[0]
    m = Bu.shape[2]
    p = Cy.shape[0]
    q = r_z.shape[1]
    npt = Cp.shape[0]
    nw = q + p
    for k in range(k0, k1):
        for s in range(3):
            v = 0.0
            for i in range(nm):
                v += Cs[s, i] * x[i, 0]
            sens_free[k, s] = v
            mv = v + noise[k, s]
            if quant_m > 0.0:
                mv = quant_m * math.floor(mv / quant_m + 0.5)
            sens_out[k, s] = mv
        for t in range(npt):
            v = 0.0
            for i in range(nm):
                v += Cp[t, i] * x[i, 0]
            pt_out[k, t] = v
        for j in range(q):
            w[j] = r_z[k, j]
        for j in range(p):
            yv = 0.0
            for s in range(3):
                yv += Cy[j, s] * sens_out[k, s]
            y_out[k, j] = yv
            w[q + j] = r_y[k, j] - yv
        for j in range(m):
            uc = 0.0
            for i in range(nw):
                uc += Dc[j, i] * w[i]
            for i in range(nc):
                uc += Cc[j, i] * xc[i]
            u_out[k, j] = uc + r_u[k, j]
        for i in range(nc):
            acc = 0.0
            for j in range(nw):
                acc += Bc[i, j] * w[j]
            for j in range(nc):
                acc += Ac[i, j] * xc[j]
            xc_tmp[i] = acc
        for i in range(nc):
            xc[i] = xc_tmp[i]
        if nd > 0:
            for j in range(m):
                ua[j] = dbuf[0, j]
            for dd in range(nd - 1):
                for j in range(m):
                    dbuf[dd, j] = dbuf[dd + 1, j]
            for j in range(m):
                dbuf[nd - 1, j] = u_out[k, j]
        else:
            for j in range(m):
                ua[j] = u_out[k, j]
        lo = 0 if n_sub <= 0 else n_nl
        for i in range(lo, nm):
            q0 = x[i, 0]
            dq = x[i, 1]
            b0 = 0.0
            b1 = 0.0
            for j in range(m):
                b0 += Bu[i, 0, j] * ua[j]
                b1 += Bu[i, 1, j] * ua[j]
            x[i, 0] = Ad[i, 0, 0] * q0 + Ad[i, 0, 1] * dq + b0
            x[i, 1] = Ad[i, 1, 0] * q0 + Ad[i, 1, 1] * dq + b1
        for _ in range(max(n_sub, 0)):
            d = 0.0
            for i in range(n_nl):
                d += c_nl[i] * x[i, 0]
            f = -k3 * d * d * d / (1.0 + k3 * d * d / k3_cap)
            d1 = 0.0
            for i in range(n_nl):
                q0 = x[i, 0]
                dq = x[i, 1]
                b0 = 0.0
                b1 = 0.0
                for j in range(m):
                    b0 += Bu_s[i, 0, j] * ua[j]
                    b1 += Bu_s[i, 1, j] * ua[j]
                x[i, 0] = Ad_s[i, 0, 0] * q0 + Ad_s[i, 0, 1] * dq + b0 + Bf_s[i, 0] * f
                x[i, 1] = Ad_s[i, 1, 0] * q0 + Ad_s[i, 1, 1] * dq + b1 + Bf_s[i, 1] * f
                d1 += c_nl[i] * x[i, 0]
            f1 = -k3 * d1 * d1 * d1 / (1.0 + k3 * d1 * d1 / k3_cap)
            df = 0.5 * (f1 - f)
            for i in range(n_nl):
                x[i, 0] += Bf_s[i, 0] * df
                x[i, 1] += Bf_s[i, 1] * df


loop_mimo_nb = njit(cache=True, fastmath=True, nogil=True)(loop_mimo_py)
"""Compiled kernel (same signature as :func:`loop_mimo_py`; the Python function without numba)."""
