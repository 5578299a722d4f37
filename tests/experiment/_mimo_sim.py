"""Helpers of the MIMO experiment tests: K_exp per loop, the exact closed loop of the twin."""

import numpy as np

from helpers.twin_kexp import TS
from helpers.twin_kexp import kexp_per_loop as diag_controller

__all__ = ["TS", "diag_controller", "exact_closed_loop"]


def exact_closed_loop(ct, K, w):
    """[Gz; Gy; I] (I + K Gy)^-1 from the twin's exact FRF: u = K (r_y - y) + r_u."""
    G = ct.frf(w).data
    p = ct.channels.n_outputs
    Kf = np.moveaxis(np.asarray(K(np.exp(1j * w * TS))), 2, 0)
    Si = np.linalg.inv(np.eye(ct.channels.n_inputs) + Kf @ G[:, -p:, :])
    return np.concatenate([G @ Si, Si], axis=1), G
