"""Well-conditioned realizations of D-K controllers for running them sample by sample (Ch. 7).

The controllers of skewed-mu D-K iteration (eq. (7.6)) come out of a synthesis on a plant
scaled by the weights and the fitted D-scales; their realizations carry input and output
matrices up to ~1e9.  The transfer function is fine, but a sample-by-sample run in double
precision (a real-time target, or the twin) of such a realization can diverge although the
closed loop is stable.  :func:`balanced_realization` rescales the states by a diagonal
similarity, which leaves the transfer function unchanged.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg

__all__ = ["balanced_realization"]


def balanced_realization(K: control.StateSpace) -> control.StateSpace:
    """Rescale the states of ``K`` so that its realization is well conditioned (same transfer function).

    A diagonal similarity ``T`` from the Parlett-Reinsch balancing of the system matrix
    ``[[A, B], [C, 0]]`` (:func:`scipy.linalg.matrix_balance`, powers of 2, states only)
    gives ``(T^-1 A T, T^-1 B, C T, D)``: the rows and columns of the states get comparable
    norms, so no state is ~1e9 times larger than another.

    Parameters
    ----------
    K : control.StateSpace
        Controller (any time base).

    Returns
    -------
    control.StateSpace
        The same controller, states rescaled; input/output labels kept.
    """
    n, m, p = K.nstates, K.ninputs, K.noutputs
    if n == 0:
        return K
    q = max(m, p)
    M = np.zeros((n + q, n + q))
    M[:n, :n], M[:n, n:n + m], M[n:n + p, :n] = K.A, K.B, K.C
    _, (scale, _perm) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    t = np.asarray(scale[:n], dtype=float)
    return control.ss(K.A * t[None, :] / t[:, None], K.B / t[:, None], K.C * t[None, :], K.D, K.dt,
                      inputs=K.input_labels, outputs=K.output_labels)
