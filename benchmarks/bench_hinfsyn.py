"""Benchmark: inferctl hinfsyn vs python-control hinfsyn (slycot SB10AD), one run, ratios.

Rows: random dense generalized plants with n = 10, 20, 50, 100 states (3 exogenous inputs and
performance outputs, 1 control, 1 measurement), the DC-servo S/KS plant in two realizations
(gamma must not depend on which), and the nine-block inferential problem
(eq. 3.12-3.14, :func:`inferctl.design.problems.nine_block_plant`) on the engineer's FEM model
(continuous) and on the twin's exact linear model (discrete, ``ts_s = 1e-3``).

python-control's ``hinfsyn`` passes the matrices to SB10AD, a *continuous-time* routine, and ignores
``dt``.  For the discrete twin plant the peer is therefore given the bilinear (Tustin) continuous
equivalent (``inferctl.lti.bilinear.d2c_matrices``, ``a = 2 / ts_s``, the same norm-preserving map
that our hinfsyn applies internally) and its controller is mapped back before its closed loop is
checked on the discrete plant.  "peer CL" is ``||F_l(P, K_peer)||`` recomputed with
``inferctl.lti.norms.hinf_norm``; a ``*`` marks a peer gamma its own controller does not achieve
(closed loop unstable or norm > gamma (1 + 1e-5)).  Each peer run is in a subprocess with a
timeout (``PEER_TIMEOUT_S``) so the whole benchmark stays within ~3 minutes; "timeout" in the table.

Run: ``.venv/bin/python benchmarks/bench_hinfsyn.py``.
"""

import math
import multiprocessing as mp
import queue
import time

import control
import numpy as np

from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
from inferctl.design.problems import nine_block_plant
from inferctl.design.weights import Weights
from inferctl.lti.bilinear import c2d_matrices, d2c_matrices, default_scale
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm
from inferctl.lti.timebase import Discrete
from inferctl.plant.fem import engineer_model
from inferctl.plant.twin import DigitalTwin

PEER_TIMEOUT_S = 30.0


def plant(n, seed):
    rng = np.random.default_rng(seed)
    m1, m2, p1, p2 = 3, 1, 3, 1
    sys = control.rss(n, p1 + p2, m1 + m2)  # random stable poles, as in python-control's tests
    A = np.asarray(sys.A)
    B = rng.standard_normal((n, m1 + m2))
    C = rng.standard_normal((p1 + p2, n))
    D = rng.standard_normal((p1 + p2, m1 + m2))
    D[p1:, m1:] = 0.0
    return GeneralizedPlant(control.ss(A, B, C, D), n_u=m2, n_y=p2)


def dc_servo_cases():
    """The DC-servo S/KS plant of tests/design/test_hinfsyn_monotone.py in two realizations.

    The second is the first under the signed diagonal similarity ``T = diag(-1, -10, 10)``: what
    separates python-control's realizations of this plant with and without slycot.
    """
    s = control.tf("s")
    G = 11.2 / ((s + 0.12) * (s + 1e-5))
    P = mixed_sensitivity_plant(G, W1=(s / 1.5 + 20.0) / (s + 20.0 * 1e-8), W2=1.0)
    T = np.diag([-1.0, -10.0, 10.0])
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.sys.A, P.sys.B, P.sys.C, P.sys.D))
    Pt = GeneralizedPlant(control.ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, D),
                          n_u=P.n_u, n_y=P.n_y)
    return [("DC servo S/KS", P), ("DC servo, T = diag(-1,-10,10)", Pt)]


def nine_block_cases():
    G = engineer_model()
    P_fem = nine_block_plant(G, Weights().for_plant(G[1, 0]))
    Gt = DigitalTwin.build().linear_model()
    P_twin = nine_block_plant(Gt, Weights().for_plant(Gt[1, 0]))
    return [("9-block FEM", P_fem), ("9-block twin (d)", P_twin)]


def _peer_worker(A, B, C, D, n_y, n_u, q):
    t = time.perf_counter()
    try:
        K, _cl, gam, _rcond = control.hinfsyn(control.ss(A, B, C, D), n_y, n_u)
    except Exception as exc:  # noqa: BLE001 - report the peer's failure in the table
        q.put(("error", type(exc).__name__, time.perf_counter() - t))
        return
    q.put(("ok", (np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D), float(gam)),
           time.perf_counter() - t))


def peer(P):
    """python-control hinfsyn in a subprocess; (gamma, closed-loop norm, seconds, note)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.sys.A, P.sys.B, P.sys.C, P.sys.D))
    disc = isinstance(P.timebase, Discrete)
    if disc:  # SB10AD is continuous-time only: give it the bilinear equivalent
        a = default_scale(P.timebase.ts_s)
        A, B, C, D = d2c_matrices(A, B, C, D, a)
    ctx = mp.get_context("spawn")  # a fresh interpreter: no forked BLAS thread pools
    q = ctx.Queue()
    proc = ctx.Process(target=_peer_worker, args=(A, B, C, D, P.n_y, P.n_u, q))
    t0 = time.perf_counter()
    proc.start()
    try:
        status, out, secs = q.get(timeout=PEER_TIMEOUT_S)  # includes the ~1-2 s spawn start-up
    except queue.Empty:
        status = "timeout"
    proc.join(2.0)
    if proc.is_alive():
        proc.terminate()  # our own child, by handle
        proc.join()
    if status == "timeout":
        return math.nan, math.nan, time.perf_counter() - t0, "timeout"
    if status != "ok":
        return math.nan, math.nan, secs, out
    Ak, Bk, Ck, Dk, gam = out
    if disc:
        Ak, Bk, Ck, Dk = c2d_matrices(Ak, Bk, Ck, Dk, a)
    K = control.ss(Ak, Bk, Ck, Dk, P.sys.dt)
    cl = hinf_norm(lft_lower(P, K))
    note = "" if cl.stable and cl.value <= gam * (1 + 1e-5) else "*"
    return gam, cl.value, secs, note


def ours(P):
    t = time.perf_counter()
    try:
        r = hinfsyn(P)
    except Exception as exc:  # noqa: BLE001 - report our failure in the table too
        return math.nan, math.nan, time.perf_counter() - t, type(exc).__name__
    return r.gamma, r.closed_loop_norm, time.perf_counter() - t, ""


def main():
    np.random.seed(0)  # noqa: NPY002 - control.rss uses the global generator
    t_all = time.perf_counter()
    cases = ([(f"random n={n}", plant(n, n)) for n in (10, 20, 50, 100)] + dc_servo_cases()
             + nine_block_cases())
    print("| case | states | ours s | peer s | ratio peer/ours | gamma ours | ours CL | "
          "gamma peer | peer CL | rel diff | note |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, P in cases:
        g_o, cl_o, t_o, err_o = ours(P)
        g_p, cl_p, t_p, note = peer(P)
        ratio = t_p / t_o if note != "timeout" else math.nan
        rel = abs(g_o - g_p) / g_p if math.isfinite(g_p) else math.nan
        t_p_txt = f">{PEER_TIMEOUT_S:.0f}" if note == "timeout" else f"{t_p:.3f}"
        print(f"| {name} | {P.n_states} | {t_o:.3f} | {t_p_txt} | {ratio:.2f} | {g_o:.6g} | "
              f"{cl_o:.6g} | {g_p:.6g} | {cl_p:.6g}{'*' if note == '*' else ''} | {rel:.2e} | "
              f"{' '.join(x for x in (err_o, note) if x)} |")
    print(f"\n`*`: the peer's gamma is not achieved by its own controller (hinf_norm of the closed "
          f"loop). Discrete twin: peer run on the bilinear continuous equivalent. "
          f"Total {time.perf_counter() - t_all:.1f} s.")


if __name__ == "__main__":
    main()
