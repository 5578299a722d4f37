"""Benchmark: inferctl hinfsyn vs python-control hinfsyn (slycot SB10AD), over seeds.

Rows: random dense generalized plants (3 exogenous inputs and performance outputs, 1 control, 1
measurement; ``control.rss`` poles) with n = 10, 20, 40 states, seeds 1-5 (``--sizes``,
``--seeds``) and, one problem each, the DC-servo S/KS plant in two realizations (gamma must not
depend on which) and the nine-block inferential problem (eq. 3.12-3.14,
:func:`inferctl.design.problems.nine_block_plant`) on the engineer's FEM model (continuous) and
on the twin's exact linear model (discrete, ``ts_s = 1e-3``).

python-control's ``hinfsyn`` passes the matrices to SB10AD, a *continuous-time* routine, and ignores
``dt``.  For the discrete twin plant the peer is therefore given the bilinear (Tustin) continuous
equivalent (``inferctl.lti.bilinear.d2c_matrices``, ``a = 2 / ts_s``, the same norm-preserving map
that our hinfsyn applies internally) and its controller is mapped back before its closed loop is
checked on the discrete plant.  A peer gamma counts as "not achieved" when its own controller's
closed loop, recomputed with ``inferctl.lti.norms.hinf_norm``, is unstable or has norm
> gamma (1 + 1e-5); the gamma difference ``|gamma_ours - gamma_peer| / gamma_peer`` is taken over
the other problems.  Each peer run is one call in a spawned subprocess (timed inside it, start-up
excluded) with a timeout (``PEER_TIMEOUT_S`` = 60 s); ours is the minimum over 2-5 calls (1 s budget)
after a warm-up call.  Ratio = peer time / ours (> 1: ours faster), median (min-max).

Run: ``nice .venv-dev/bin/python benchmarks/bench_hinfsyn.py``; writes
``benchmarks/results/hinfsyn.md`` (copied into the README by ``benchmarks/readme_tables.py``).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import math
import multiprocessing as mp
import queue
import statistics
import time

import control
import numpy as np

from bench_report import Run, Spread, best_time_s, publish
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

PEER_TIMEOUT_S = 60.0  # the twin problem takes ~7 s idle, ~4x that on a loaded machine


def plant(n, seed):
    rng = np.random.default_rng(seed)
    np.random.seed(seed)  # noqa: NPY002 - control.rss uses the global generator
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
    c, t = time.process_time(), time.perf_counter()
    try:
        K, _cl, gam, _rcond = control.hinfsyn(control.ss(A, B, C, D), n_y, n_u)
    except Exception as exc:  # noqa: BLE001 - report the peer's failure in the table
        q.put(("error", type(exc).__name__, (time.perf_counter() - t, time.process_time() - c)))
        return
    q.put(("ok", (np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D), float(gam)),
           (time.perf_counter() - t, time.process_time() - c)))


def peer(P):
    """python-control hinfsyn in a subprocess; (gamma, CL norm, (wall, CPU) seconds, note)."""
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
        return math.nan, math.nan, (time.perf_counter() - t0, math.nan), "timeout"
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
    """(gamma, closed-loop norm, best (wall, CPU) times [s], error name)."""
    try:
        r = hinfsyn(P)
    except Exception as exc:  # noqa: BLE001 - report our failure in the table too
        return math.nan, math.nan, (math.nan, math.nan), type(exc).__name__
    t = best_time_s(lambda: hinfsyn(P), warmup=False, min_repeats=2, max_repeats=5, budget_s=1.0)
    return r.gamma, r.closed_loop_norm, (t.wall_s, t.cpu_s), ""


def measure(P):
    g_o, cl_o, t_o, err_o = ours(P)
    g_p, cl_p, t_p, note = peer(P)
    return {"g_o": g_o, "cl_o": cl_o, "t_o": t_o[0], "c_o": t_o[1], "err_o": err_o, "g_p": g_p,
            "cl_p": cl_p, "t_p": t_p[0], "c_p": t_p[1], "note": note}


def row(name, n, res):
    ok = [r for r in res if not r["note"] and math.isfinite(r["g_o"])]
    timed = [r for r in res if r["note"] in ("", "*") and math.isfinite(r["t_o"])]
    ratios = [r["t_p"] / r["t_o"] for r in timed]
    cpu_ratios = [r["c_p"] / r["c_o"] for r in timed]
    rel = f"{max(abs(r['g_o'] - r['g_p']) / r['g_p'] for r in ok):.0e}" if ok else "-"
    peer_bad = sum(r["note"] == "*" for r in res)
    timeouts = sum(r["note"] == "timeout" for r in res)
    errors = [r["note"] for r in res if r["note"] not in ("", "*", "timeout")]
    ours_bad = sum(bool(r["err_o"]) or not r["cl_o"] <= r["g_o"] * (1 + 1e-5) for r in res)
    notes = [f"peer gamma not achieved: {peer_bad}"] if peer_bad else []
    notes += [f"peer timeout (> {PEER_TIMEOUT_S:.0f} s): {timeouts}"] if timeouts else []
    notes += [f"peer error: {', '.join(sorted(set(errors)))}"] if errors else []
    notes += [f"ours failed or not achieved: {ours_bad}"] if ours_bad else []
    t_p = [r["t_p"] for r in res if r["note"] in ("", "*")]
    t_p_txt = f"{statistics.median(t_p):.3g}" if t_p else f"> {PEER_TIMEOUT_S:.0f}"
    gam = ""
    if len(res) == 1:
        r = res[0]
        gam = f" ours {r['g_o']:.6g} (CL {r['cl_o']:.6g}), peer {r['g_p']:.6g} (CL {r['cl_p']:.6g})"
    return (f"| {name} | {n} | {len(res)} | {statistics.median(r['t_o'] for r in res):.3g} | "
            f"{t_p_txt} | {Spread.of(ratios).fmt()} | {Spread.of(cpu_ratios).fmt()} | {rel} | "
            f"{'; '.join(notes) if notes else '-'}{';' if notes and gam else ''}{gam} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 20, 40])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1..N per size")
    ap.add_argument("--name", default="hinfsyn", help="results file benchmarks/results/NAME.md")
    args = ap.parse_args()
    run = Run()
    lines = [
        (f"H-infinity synthesis, `benchmarks/bench_hinfsyn.py` (gamma tolerance 1e-4): random plants "
         f"over {args.seeds} seeds per size, and four fixed problems. Ours: minimum over 2-5 calls; "
         "python-control `hinfsyn` (SB10AD): one call per problem. **Ratio = peer time / ours "
         "(> 1: ours faster)**, median (min-max), of wall and of process CPU times; gamma rel. "
         "diff. over the problems where the peer's own controller achieves its gamma (closed "
         "loop re-checked with our `hinf_norm`, "
         '"CL"). The discrete twin problem is given to the peer as its bilinear continuous '
         "equivalent."),
        "",
        ("| problem | states | problems | ours [s] | peer [s] | peer time / ours | "
         "same, CPU time | gamma rel. diff. | notes |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    families = [(f"random, n = {n}", n, [plant(n, seed) for seed in range(1, args.seeds + 1)])
                for n in args.sizes]
    families += [(name, P.n_states, [P]) for name, P in dc_servo_cases() + nine_block_cases()]
    for name, n, plants in families:
        lines.append(row(name, n, [measure(P) for P in plants]))
        print(lines[-1], flush=True)
    lines += ["", "Times are medians over the problems. " + run.footer()]
    print()
    publish(args.name, "\n".join(lines))


if __name__ == "__main__":
    main()
