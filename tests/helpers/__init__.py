"""Shared test helpers, imported as ``from helpers import ...`` (``pythonpath = ["tests"]``).

An importable module instead of ``from conftest import ...``: with several test folders in one
run, ``conftest`` resolves to whichever folder's conftest was imported first.
"""

import control
import numpy as np

from inferctl.lti.genplant import GeneralizedPlant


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
