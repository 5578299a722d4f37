"""Shared test helpers, imported as ``from helpers import ...`` (``pythonpath = ["tests"]``).

An importable module instead of ``from conftest import ...``: with several test folders in one
run, ``conftest`` resolves to whichever folder's conftest was imported first.
"""

import control
import numpy as np

from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.realization import minimal_realization


def random_plant(rng, *, d22=False, n_range=(2, 8)):
    """Random dense generalized plant (continuous), dims (n, m1, m2, p1, p2) with m2<=p1, p2<=m1."""
    n = int(rng.integers(*n_range))
    m1 = int(rng.integers(1, 4))
    p1 = int(rng.integers(1, 4))
    m2 = int(rng.integers(1, p1 + 1))
    p2 = int(rng.integers(1, m1 + 1))
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m1 + m2))
    C = rng.standard_normal((p1 + p2, n))
    D = rng.standard_normal((p1 + p2, m1 + m2))
    if not d22:
        D[p1:, m1:] = 0.0
    return GeneralizedPlant(control.ss(A, B, C, D), n_u=m2, n_y=p2), (A, B, C, D, n, m1, m2, p1, p2)


def rel_err(a, b):
    """Largest elementwise error relative to the largest magnitude of ``b``."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def tf_matrix_ss(rows, dt=None):
    """State space of a matrix of SISO transfer functions, without slycot.

    python-control converts a MIMO transfer function to state space only with slycot
    (td04ad), an optional oracle here; this realizes every entry on its own (scipy's SISO
    conversion), places them block-diagonally and sums the outputs of each row and feeds
    each column's input, then removes the repeated modes (``minimal_realization``).  The
    transfer function is exact; only the realization differs from td04ad's.

    Parameters
    ----------
    rows : list of list of control.TransferFunction
        ``rows[i][j]`` is the entry from input ``j`` to output ``i`` (SISO, one time base).
    dt : float, optional
        The time base of the result (``None``: continuous).
    """
    p, m = len(rows), len(rows[0])
    blocks = [control.ss(g) for row in rows for g in row]
    n = sum(b.nstates for b in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    C = np.zeros((p, n))
    D = np.zeros((p, m))
    k = 0
    for idx, b in enumerate(blocks):
        i, j = divmod(idx, m)
        s = slice(k, k + b.nstates)
        A[s, s] = np.asarray(b.A)
        B[s, j] = np.asarray(b.B)[:, 0]
        C[i, s] = np.asarray(b.C)[0]
        D[i, j] = float(np.asarray(b.D)[0, 0])
        k += b.nstates
    sys = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    return minimal_realization(sys)
