"""Regression: co-inner LCF of a companion-form controller row on which scipy's balanced DARE fails.

The row ``H = [1.5 Ks, Ks, 1]`` of a shaped experimental controller ``Ks = W1^-1 K_exp``
(discrete, 1 kHz), as the pipeline built it from a 40 s experiment.  scipy's balanced solver
raised "Reordering of (A, B) failed"; the factorization must still succeed.  Reference:
Def. 4.3 (co-inner N N~ = I) and H = M^-1 N, checked on a grid.
"""

import control
import numpy as np

from inferctl.lti.coprime import coinner_lcf
from inferctl.lti.coprime_checks import factorization_residual, is_coinner

A = np.array(
    [
        [2.8513270833185707, -2.9750585769544595, -1.3414396308691432, 0.21999187269792544],
        [0.9999999999999999, 7.50449176575552e-16, 3.3206708629770264e-16, -1.7069483673296538e-16],
        [0.0, -0.9999999999999998, 1.3003856108002306e-15, 3.1025836268353173e-16],
        [0.0, 0.0, 0.9999999999999992, -7.771561172376096e-16],
    ]
)
B = np.array([[-1.5, -1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
C = np.array([[-0.05709430904520191, 0.1345644383090971, 0.09649894780903369, -0.019164830361906467]])
D = np.array([[0.1049223188298235, 0.06994821255321566, 1.0]])


def test_companion_form_row_factorizes():
    H = control.ss(A, B, C, D, 1e-3)
    f = coinner_lcf(H)
    w = 2 * np.pi * np.logspace(-1, np.log10(499.0), 300)
    assert is_coinner(f.N, w, tol=1e-8).ok
    assert factorization_residual(f, H, w, tol=1e-8).ok
