"""hinfsyn (thesis App. A, Thm A.1) against an independent LMI oracle (cvxpy + CLARABEL).

Continuous time: the optimal level from the solvability LMIs of Gahinet & Apkarian (1994), Thm 4.3
(for D22 = 0, which does not change gamma_opt: loop shifting), with N_X a basis of the null space
of [B2' D12'] and N_Y of [C2 D21]:

    [N_X 0; 0 I]' [A R + R A'   R C1'    B1  ] [N_X 0; 0 I] <= 0
                  [C1 R        -g I      D11 ]
                  [B1'          D11'    -g I ]

    [N_Y 0; 0 I]' [A' S + S A   S B1     C1' ] [N_Y 0; 0 I] <= 0,     [R I; I S] >= 0,
                  [B1' S       -g I      D11']
                  [C1           D11     -g I ]

minimize g (linear in R, S, g).  The infimum of g over these (non-strict) LMIs is gamma_opt.
Discrete time: the discrete bounded-real lemma on the closed loop of our controller,
``[A'PA - P + C'C, A'PB + C'D; B'PA + D'C, B'PB + D'D - g2 I] <= 0``, ``P >= 0``, min g2 = ||F_l||^2.
"""

import control
import numpy as np
import pytest
import scipy.linalg

from helpers import random_plant
from inferctl.design.hinfsyn import hinfsyn
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm

cp = pytest.importorskip("cvxpy")

_OK = ("optimal",)
_GAMMA_REL_TOL = 1e-7  # hinfsyn's bisection tolerance in the comparison below


def _sym_expr(E):
    return 0.5 * (E + E.T)


# residual tolerances of the two solvers as called in ``_lmi``: CLARABEL's defaults (tol_feas =
# tol_gap_rel = tol_gap_abs = 1e-8, clarabel.DefaultSettings) and the SCS eps passed below
_SOLVER_TOL = {"CLARABEL": 1e-8, "SCS": 1e-9}


def _lmi(P, gamma=None, z_scale=1.0, *, with_size=False):
    """Gahinet-Apkarian LMIs: with ``gamma=None`` minimize g and return it; with a level, return
    True (feasible), False (certified infeasible) or None (any other solver status).

    With ``with_size`` (minimization only) return ``(g, tol, size)``: the residual tolerance of
    the solver that ended "optimal", and ``size = 1 + ||R||_F + ||S||_F`` (scaled coordinates),
    the size of the returned point, for the error bound of the test below.

    Scaling (gamma_opt is covariant with it, so the comparison is unaffected): the performance
    output is divided by ``z_scale`` (so the LMI levels are ~1) and the state coordinates are
    balanced (``scipy.linalg.matrix_balance``, a diagonal similarity).
    """
    A, B1, B2, C1, C2, D11, D12, D21, _ = (np.asarray(M, dtype=float) for M in P.blocks())
    C1, D11, D12 = C1 / z_scale, D11 / z_scale, D12 / z_scale
    _, (t, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    A, B1, B2 = A * t[None, :] / t[:, None], B1 / t[:, None], B2 / t[:, None]
    C1, C2 = C1 * t[None, :], C2 * t[None, :]
    n, m1, p1 = A.shape[0], B1.shape[1], C1.shape[0]
    NX = scipy.linalg.null_space(np.hstack([B2.T, D12.T]))  # basis of ker [B2' D12']
    NY = scipy.linalg.null_space(np.hstack([C2, D21]))  # basis of ker [C2 D21]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable() if gamma is None else gamma / z_scale
    MX = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                  [C1 @ R, -g * np.eye(p1), D11],
                  [B1.T, D11.T, -g * np.eye(m1)]])
    MY = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                  [B1.T @ S, -g * np.eye(m1), D11.T],
                  [C1, D11, -g * np.eye(p1)]])
    TX = scipy.linalg.block_diag(NX, np.eye(m1))
    TY = scipy.linalg.block_diag(NY, np.eye(p1))
    cons = [_sym_expr(TX.T @ MX @ TX) << 0, _sym_expr(TY.T @ MY @ TY) << 0,
            cp.bmat([[R, np.eye(n)], [np.eye(n), S]]) >> 0]
    # at a fixed level, minimize trace(R + S) (bounded below: [R I; I S] >= 0 gives R, S > 0)
    prob = cp.Problem(cp.Minimize(g if gamma is None else cp.trace(R) + cp.trace(S)), cons)
    for solver, opts in ((cp.CLARABEL, {}), (cp.SCS, {"eps": _SOLVER_TOL["SCS"], "max_iters": 50000})):
        try:
            prob.solve(solver=solver, **opts)
        except cp.error.SolverError:
            continue  # numerical failure of this solver: try the next one
        if prob.status in ("optimal", "infeasible"):
            break
    else:
        return (None, None, None) if with_size else None
    if gamma is not None:
        return prob.status == "optimal"
    if prob.status != "optimal" or g.value is None:
        return (None, None, None) if with_size else None
    if not with_size:
        return float(g.value) * z_scale
    size = 1.0 + float(np.linalg.norm(R.value)) + float(np.linalg.norm(S.value))
    return float(g.value) * z_scale, _SOLVER_TOL[solver], size


def _moderate_plant(rng, *, unstable):
    """Random plant of conftest.random_plant (2-4 states), scaled so the LMIs are well posed:
    spectrum of A shifted to max Re = -0.5 (stable) or +0.5 (unstable), D11 scaled by 0.3."""
    while True:
        _, (A, B, C, D, n, m1, m2, p1, p2) = random_plant(rng, n_range=(2, 5))
        A = A - (np.max(np.linalg.eigvals(A).real) + (-0.5 if unstable else 0.5)) * np.eye(n)
        D = D.copy()
        D[:p1, :m1] *= 0.3
        if np.any(D[:p1, :m1]):
            return GeneralizedPlant(control.ss(A, B, C, D), n_u=m2, n_y=p2), A


@pytest.mark.oracle
def test_gamma_matches_gahinet_apkarian_lmis():
    # Two LMI references per plant, each used only if CLARABEL (then SCS) ends "optimal" or
    # "infeasible" (never "..._inaccurate"):
    #  (a) the minimized Gahinet-Apkarian level agrees with ours to the error bound of both
    #      (derived at the assertion);
    #  (b) the GA LMIs are certified infeasible at 0.9999 * ours (ours is not above gamma_opt by
    #      more than 1e-4; at the optimum (R, S) can be nearly unbounded and (a) loses digits).
    # The upper side, gamma_opt <= ours, is our controller's closed-loop norm (re-checked here).
    rng = np.random.default_rng(2024)
    compared, tried, n_unstable, worst = 0, 0, 0, 0.0
    while tried < 20:
        P, A = _moderate_plant(rng, unstable=tried % 2 == 1)
        tried += 1
        r = hinfsyn(P, gamma_rel_tol=_GAMMA_REL_TOL)
        assert hinf_norm(lft_lower(P, r.controller)).value <= r.gamma * (1 + 1e-6)
        g, tol, size = _lmi(P, z_scale=r.gamma, with_size=True)
        lo = _lmi(P, r.gamma * (1 - 1e-4), z_scale=r.gamma)
        if g is None and lo is None:
            continue  # the solvers reported inaccurate statuses: no reference for this plant
        compared += 1
        n_unstable += bool(np.max(np.linalg.eigvals(A).real) > 0)
        if g is not None:
            # Error bound of (a), relative (the LMIs are scaled so that the level is ~1):
            #  - ours: the bisection stops with gamma_opt <= ours <= gamma_opt (1 + gamma_rel_tol);
            #  - the LMI's level: the solver stops at relative gap <= tol and residuals <= tol
            #    (inf-norm).  Weak duality with a dual residual r_d gives, for the near-optimal
            #    primal point x, g - gamma_opt <= gap + |<r_d, x>| <= tol + sqrt(N) tol ||x||_2
            #    (N variables, ||r_d||_2 <= sqrt(N) ||r_d||_inf), and the same with the primal
            #    residual below.  Here the infimum is approached as (R, S) grow without bound
            #    (X Y -> gamma^2 I at gamma_opt), so ||x|| ~ 1 + ||R||_F + ||S||_F reaches 1e4-1e6
            #    and the level loses digits in proportion (measured |rel diff| / (tol size) <= 1.45
            #    over the 20 plants under OpenBLAS Haswell, Sandybridge and Prescott kernels,
            #    against the bound's sqrt(N) = 4.6..5.6).
            n_var = P.sys.nstates * (P.sys.nstates + 1) + 1  # R, S symmetric, and g
            bound = _GAMMA_REL_TOL + tol * (1.0 + np.sqrt(n_var) * size)
            worst = max(worst, abs(g - r.gamma) / r.gamma / bound)
            assert abs(g - r.gamma) / r.gamma <= bound, (r.gamma, g, bound)
        if lo is not None:
            assert not lo, f"GA LMIs feasible at 0.9999 * gamma = {r.gamma:.8g}"
    print(f"compared {compared}/{tried} ({n_unstable} open-loop unstable), worst rel diff "
          f"of the minimized level / its bound {worst:.2f}")
    assert compared >= 0.6 * tried
    assert n_unstable >= 3


def _discrete_brl_norm(cl):
    A, B, C, D = (np.asarray(M, dtype=float) for M in (cl.A, cl.B, cl.C, cl.D))
    n, m = B.shape
    X = cp.Variable((n, n), symmetric=True)
    g2 = cp.Variable()
    M = cp.bmat([[A.T @ X @ A - X + C.T @ C, A.T @ X @ B + C.T @ D],
                 [B.T @ X @ A + D.T @ C, B.T @ X @ B + D.T @ D - g2 * np.eye(m)]])
    prob = cp.Problem(cp.Minimize(g2), [_sym_expr(M) << 0, X >> 0])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return None
    return float(np.sqrt(g2.value)) if prob.status in _OK else None


def test_discrete_closed_loop_bounded_real_lemma():
    # CLARABEL reports "inaccurate" on some of these closed loops (and which ones changes with
    # round-off-level differences of the controller realization), so six plants are tried
    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(6):
        Pc, _ = random_plant(rng, n_range=(2, 4))
        Pd = GeneralizedPlant(control.c2d(Pc.sys, 0.1), n_u=Pc.n_u, n_y=Pc.n_y)
        r = hinfsyn(Pd, suboptimal=1.05)  # not at the optimum: a well-conditioned closed loop
        cl = lft_lower(Pd, r.controller)
        val = _discrete_brl_norm(cl)
        if val is None:
            continue
        checked += 1
        assert val <= r.gamma * (1 + 1e-5)
        assert val == pytest.approx(hinf_norm(cl).value, rel=1e-4)
    assert checked >= 3
