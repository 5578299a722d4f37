"""cvxpy LMI oracle of the D-scaled mu upper bound (test and benchmark helper, not library code).

``mu_ub(M)^2 = min t`` s.t. ``M^H X_L M <= t X_R`` with ``X`` commuting with the structure
(Doyle 1982; Packard & Doyle 1993, Sec. 9).  Solved by bisection on ``t``: at each level the SDP
``min s  s.t.  M^H X_L M - t X_R <= s I,  X >= 0,  tr X_R = n_w`` is feasible (``s < 0``) iff the
level is strictly attainable.  With fixed blocks (skewed mu) only the free columns carry ``t``.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

from inferctl.robust.blocks import BlockStructure

__all__ = ["lmi_upper_bound"]


def _blockdiag(parts: list[object]) -> object:
    n = len(parts)
    rows = []
    for i in range(n):
        row = []
        for j in range(n):
            if i == j:
                row.append(parts[i])
            else:
                row.append(np.zeros((parts[i].shape[0], parts[j].shape[1])))
        rows.append(row)
    return cp.bmat(rows)


def lmi_upper_bound(M: np.ndarray, structure: BlockStructure, *, rtol: float = 1e-7,
                    skewed: bool = False) -> float:
    """Upper bound ``min_D sigma(D_L M D_R^-1)`` (or the skewed level) by cvxpy/Clarabel."""
    L, R, RP, RF = [], [], [], []
    for b in structure.blocks:
        if b.kind == "full":
            x = cp.Variable(nonneg=True)
            L.append(x * np.eye(b.n_z))
            Rb = x * np.eye(b.n_w)
        else:
            X = cp.Variable((b.n_z, b.n_z), hermitian=True)
            L.append(X)
            Rb = X
        R.append(Rb)
        fixed = skewed and b.fixed
        RP.append(Rb * 0 if fixed else Rb)
        RF.append(Rb if fixed else Rb * 0)
    XL, XR = _blockdiag(L), _blockdiag(R)
    XRp, XRf = _blockdiag(RP), _blockdiag(RF)
    nw = M.shape[1]
    s = cp.Variable()
    t = cp.Parameter(nonneg=True)
    C = M.conj().T @ XL @ M
    lhs = C - t * XRp - XRf
    cons = [lhs << s * np.eye(nw), XL >> 0, cp.real(cp.trace(XR)) == nw]
    prob = cp.Problem(cp.Minimize(s), cons)
    lo, hi = 0.0, float(np.linalg.norm(M, 2) ** 2) * 1.001 + 1e-12
    if skewed:
        hi = 1e6 * hi + 1.0
    for _ in range(200):
        if hi - lo <= rtol * hi:
            break
        t.value = 0.5 * (lo + hi)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "solution may be inaccurate": the status is checked
            try:
                prob.solve(solver="CLARABEL")
            except cp.error.SolverError:
                prob.solve(solver="SCS", eps=1e-9, max_iters=100000)
        if prob.status in ("optimal", "optimal_inaccurate") and s.value is not None and s.value < 0:
            hi = float(t.value)
        else:
            lo = float(t.value)
    return float(np.sqrt(hi))
