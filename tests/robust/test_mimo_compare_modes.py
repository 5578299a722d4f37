"""Modal participation of the actuators (issue 20 item 6), against the symmetry of the beam.

Reference: with equal gains, sensors on the actuators and the bracket at the centre
(``TwinParams.symmetric()``, ``bracket_x_m = 0.25``) the structure is mirror-symmetric about the
centre, so every mode is symmetric or antisymmetric (FEM eigenvectors of a symmetric pencil):
the centre actuator has zero modal force on the
antisymmetric (rotational) modes, the outer ones have equal (symmetric) or opposite
(antisymmetric) forces, and the null direction of the static ``Gy`` is symmetric.

Tolerance: an eigenvector of a symmetric pencil is exact to about ``eps kappa / gap`` (Davis-Kahan),
with ``kappa`` the condition of the stiffness against the mass matrix (the FEM's frequencies span
0.5 Hz to tens of kHz: ``kappa ~ 1e9``) and relative gaps of the lowest modes ~0.1-1, so about
``2e-16 * 1e9 / 0.1 = 2e-6`` of the largest shape value. 1e-8 held under one OpenBLAS kernel and
failed under another (8.3e-8 on the 10 Hz rotation, OPENBLAS_CORETYPE=Sandybridge): the bound is
``TOL = 2e-6``, still 500x below the smallest participation the comparison reports (0.1 %).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.robust.mimo_compare_modes import modal_participation, participation_markdown

#: Relative accuracy of the FEM eigenvectors (module docstring: eps kappa / gap).
TOL = 2e-6


def test_centre_actuator_is_at_the_node_of_every_rotational_mode():
    params = dataclasses.replace(TwinParams(bracket_k3_n_m3=0.0).symmetric(), bracket_x_m=0.25)
    mp = modal_participation(DigitalTwin.build(params), f_max_hz=700.0)
    scale = np.max(np.abs(mp.actuators))
    rot = np.array([k == "rotation" for k in mp.kinds])
    assert rot.sum() >= 3
    a = mp.actuators
    assert np.all(np.abs(a[rot, 1]) <= TOL * scale)
    assert np.allclose(a[rot, 0], -a[rot, 2], atol=TOL * scale)
    assert np.allclose(a[~rot, 0], a[~rot, 2], atol=TOL * scale)
    assert abs(mp.null_direction[0] - mp.null_direction[2]) <= TOL
    assert np.all(np.abs(mp.null_force[rot]) <= TOL * scale)
    assert "| rotation |" in participation_markdown(mp)
