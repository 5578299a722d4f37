"""Skogestad & Postlethwaite (2005) distillation mu-synthesis problem, Sec. 8.12.4, Table 8.2.

Plant ``G = 1/(75 s + 1) [[87.8, -86.4], [108.2, -109.6]]``, diagonal input uncertainty
``W_I = (s + 0.2)/(0.5 s + 1) I``, performance weight ``W_P = (s/2 + 0.05)/(s + 5e-6) I``
(``M = 2``, ``omega_B* = 0.05``, ``A = 1e-4``).  Generalized plant with
``w = [u_Delta (2); w (2)]``, ``u`` (2) and ``z = [y_Delta (2); z (2)]``, ``v`` (2)::

    y_Delta = W_I u,   e = G (u + u_Delta) + w,   z = W_P e,   v = -e.

Structure: two 1x1 full blocks (input uncertainty) and a 2x2 full performance block.
Reference: Table 8.2 gives the peak mu after three D-K iterations with 4th-order D-scales as
1.019 (the first K-step: gamma 1.1823).
"""

from __future__ import annotations

import control
import numpy as np

from inferctl.lti.genplant import GeneralizedPlant
from inferctl.robust.blocks import BlockStructure, full_block

REFERENCE_PEAK_MU = 1.019


def plant() -> tuple[GeneralizedPlant, BlockStructure]:
    """Return the generalized plant (states ``x_G, x_WI, x_WP``) and the block structure."""
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    pw = 5e-6
    # x_G' = -x_G/75 + G0/75 (u + u_Delta);  x_WI' = -2 x_WI + u;  x_WP' = -pw x_WP + x_G + w
    A = np.block([[-I2 / 75, Z2, Z2], [Z2, -2 * I2, Z2], [I2, Z2, -pw * I2]])
    B = np.block([[G0 / 75, Z2, G0 / 75], [Z2, Z2, I2], [Z2, I2, Z2]])
    # y_Delta = -3.6 x_WI + 2 u;  z = (0.05 - 0.5 pw) x_WP + 0.5 (x_G + w);  v = -(x_G + w)
    C = np.block([[Z2, -3.6 * I2, Z2], [0.5 * I2, Z2, (0.05 - 0.5 * pw) * I2], [-I2, Z2, Z2]])
    D = np.block([[Z2, Z2, 2 * I2], [Z2, 0.5 * I2, Z2], [Z2, -I2, Z2]])
    return (GeneralizedPlant(control.ss(A, B, C, D), n_u=2, n_y=2),
            BlockStructure((full_block(1), full_block(1), full_block(2))))
