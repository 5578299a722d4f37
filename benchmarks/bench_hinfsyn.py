"""Benchmark: inferctl hinfsyn vs python-control hinfsyn (slycot SB10AD), one run, ratios.

Random stable-or-not dense generalized plants with n = 10, 20, 50, 100 states, 2 exogenous inputs
and outputs plus 1 control / 1 measurement; the gamma of each and the time ratio (peer / ours).
If ``inferctl.design.problems`` provides the nine-block problem, it is timed too (hook below).
"""

import importlib
import time

import control
import numpy as np

from inferctl.design.hinfsyn import hinfsyn, lft_lower
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hinf_norm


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


def timed(f):
    t = time.perf_counter()
    try:
        out = f()
    except Exception as exc:  # noqa: BLE001 - report the peer's failure in the table
        return None, time.perf_counter() - t, type(exc).__name__
    return out, time.perf_counter() - t, ""


def peer_gamma(P):
    K, _cl, gam, _rcond = control.hinfsyn(P.sys, P.n_y, P.n_u)
    nr = hinf_norm(lft_lower(P, K))
    return gam, nr.value


def main():
    np.random.seed(0)  # noqa: NPY002 - control.rss uses the global generator
    print(f"{'case':>14} {'ours s':>9} {'peer s':>9} {'ratio':>7} {'gamma ours':>12} "
          f"{'gamma peer':>12} {'peer CL norm':>13} {'rel diff':>9}")
    cases = [(f"random n={n}", plant(n, n)) for n in (10, 20, 50, 100)]
    try:
        problems = importlib.import_module("inferctl.design.problems")
        if hasattr(problems, "benchmark_nine_block"):
            cases.append(("nine-block", problems.benchmark_nine_block()))
    except ImportError:
        pass  # hook: the nine-block problem joins the table once inferctl.design.problems exists
    for name, P in cases:
        r, t_ours, err_o = timed(lambda P=P: hinfsyn(P))
        pg, t_peer, err_p = timed(lambda P=P: peer_gamma(P))
        g_o = r.gamma if r else float("nan")
        g_p, cl_p = pg if pg else (float("nan"), float("nan"))
        print(f"{name:>14} {t_ours:9.3f} {t_peer:9.3f} {t_peer / t_ours:7.2f} {g_o:12.6g} "
              f"{g_p:12.6g} {cl_p:13.6g} {abs(g_o - g_p) / g_p:9.2e} {err_o}{err_p}")


if __name__ == "__main__":
    main()
