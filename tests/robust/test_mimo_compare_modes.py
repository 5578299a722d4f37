"""Modal participation of the actuators (issue 20 item 6), against the symmetry of the beam.

Reference: with equal gains, sensors on the actuators and the bracket at the centre
(``TwinParams.symmetric()``, ``bracket_x_m = 0.25``) the structure is mirror-symmetric about the
centre, so every mode is symmetric or antisymmetric (FEM eigenvectors of a symmetric pencil;
rounding 1e-8 of the largest shape value allowed): the centre actuator has zero modal force on the
antisymmetric (rotational) modes, the outer ones have equal (symmetric) or opposite
(antisymmetric) forces, and the null direction of the static ``Gy`` is symmetric.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.robust.mimo_compare_modes import modal_participation, participation_markdown


def test_centre_actuator_is_at_the_node_of_every_rotational_mode():
    params = dataclasses.replace(TwinParams(bracket_k3_n_m3=0.0).symmetric(), bracket_x_m=0.25)
    mp = modal_participation(DigitalTwin.build(params), f_max_hz=700.0)
    scale = np.max(np.abs(mp.actuators))
    rot = np.array([k == "rotation" for k in mp.kinds])
    assert rot.sum() >= 3
    a = mp.actuators
    assert np.all(np.abs(a[rot, 1]) <= 1e-8 * scale)
    assert np.allclose(a[rot, 0], -a[rot, 2], atol=1e-8 * scale)
    assert np.allclose(a[~rot, 0], a[~rot, 2], atol=1e-8 * scale)
    assert abs(mp.null_direction[0] - mp.null_direction[2]) <= 1e-8
    assert np.all(np.abs(mp.null_force[rot]) <= 1e-8 * scale)
    assert "| rotation |" in participation_markdown(mp)
