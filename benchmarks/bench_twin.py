"""Closed-loop simulation speed: twin kernel vs python-control and scipy on the same loop.

The peers simulate the *linear* closed loop of the twin's exact model
(``DigitalTwin.linear_closed_loop``, python-control ``StateSpace``) with the
experimental controller of eq. (4.19); the twin runs its full kernel (noise,
quantization, and a second row with the nonlinear bracket).  Slow peers get shorter
records; rates are samples per second.
"""

import math
import time

import control
import numpy as np
import scipy.signal

from inferctl.plant.twin import DigitalTwin, TwinParams

TS = 1e-3


def kexp(twin):
    w = [2 * math.pi * f for f in (3.67, 77.0, 2.75, 121.0)]
    K = (control.tf([1 / w[0], 1], [1 / w[1], 1]) * control.tf([1 / w[2], 1], [1, 0])
         * control.tf([1], [1 / w[3], 1]))
    Kd = control.c2d(K, TS, "tustin")
    wc = 2 * math.pi * 11.0
    gy = twin.frf(np.array([wc])).response("y", "u")[0]
    return control.ss(Kd * (1 / abs(gy * Kd(np.exp(1j * wc * TS)))))


def rate(fn, n, repeat=3):
    """Samples per second, best of ``repeat`` runs (timeit practice: the minimum is the least
    disturbed by other load on a shared machine); the same for every simulator."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, time.perf_counter() - t0)
    return n / best


def main():
    twin_lin = DigitalTwin.build(TwinParams().linear())
    twin = DigitalTwin.build()
    K = kexp(twin)
    cl = twin_lin.linear_closed_loop(K)
    rng = np.random.default_rng(0)
    n_big, n_small = 1_200_000, 100_000
    ru = rng.standard_normal(n_big)
    twin.run_closed_loop(K, r_u=ru[:100], seed=0)  # JIT warm-up / cache load
    t0 = time.perf_counter()
    twin_lin.run_closed_loop(K, r_u=ru[:100], seed=0)
    warm = time.perf_counter() - t0

    def ours_lin(n):
        twin_lin.run_closed_loop(K, r_u=ru[:n], seed=0)

    def ours_full(n):
        twin.run_closed_loop(K, r_u=ru[:n], seed=0)

    U = np.vstack([np.zeros(n_small), np.zeros(n_small), ru[:n_small]])

    def pc(n):
        control.forced_response(cl, U=U[:, :n])

    A, B, C, D = (np.asarray(m) for m in (cl.A, cl.B, cl.C, cl.D))

    def sp(n):
        scipy.signal.dlsim((A, B, C, D, TS), U[:, :n].T)

    rows = [
        ("twin kernel, linear (noise off)", rate(ours_lin, n_big), n_big),
        ("twin kernel, full (noise, quant., nonlinear)", rate(ours_full, n_big), n_big),
        ("python-control forced_response", rate(pc, n_small), n_small),
        ("scipy.signal.dlsim", rate(sp, n_small), n_small),
    ]
    print(f"closed loop: {cl.nstates} states ({twin.modal.n_modes} modes, K of order {K.nstates}); "
          f"warm call {warm * 1e3:.1f} ms")
    lin, full = rows[0][1], rows[1][1]
    print(f"{'simulator':48s} {'samples':>9s} {'samples/s':>12s} {'lin/this':>9s} {'full/this':>9s}")
    for name, r, n in rows:
        print(f"{name:48s} {n:9d} {r:12.3e} {lin / r:9.1f} {full / r:9.1f}")


if __name__ == "__main__":
    main()
