"""Hermite finite-element beam and the engineer's model (thesis Sec. 2.3, Fig. 2.5)."""

import math

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.plant.beam import Beam, BeamGeometry, eigenfrequencies_hz, mode_shapes
from inferctl.plant.fem import (
    GroundSpring,
    Oscillator,
    PointMass,
    assemble,
    engineer_model,
    engineer_modes_hz,
    modal_analysis,
)


def test_fem_converges_to_analytical_free_free():
    beam = Beam()
    exact = eigenfrequencies_hz(beam, 4, rigid=False)  # closed form (eq. 2.16)
    errs = []
    for ne in (5, 10, 20, 40):
        f = modal_analysis(assemble(beam, ne)).freqs_hz
        np.testing.assert_allclose(f[:2], 0.0, atol=1e-6)
        errs.append(np.abs(f[2:6] / exact - 1))
    errs = np.array(errs)
    assert np.all(errs[1:] < errs[:-1])  # monotone convergence per mode
    assert np.max(errs[-1]) < 1e-4


def test_fem_modes_match_analytical_shapes():
    beam = Beam()
    modal = modal_analysis(assemble(beam, 40))
    x = np.linspace(0, 0.5, 11)
    fem_w = modal.shapes_at(x)[2:5]
    ana_w = mode_shapes(beam, x, 3, rigid=False)
    for a, b in zip(fem_w, ana_w, strict=True):
        s = np.sign(a @ b)
        np.testing.assert_allclose(s * a, b, atol=1e-3 * np.abs(b).max())


def test_modes_mass_orthonormal():
    fem = assemble(Beam(), 15, point_masses=[PointMass(0.123, 0.01)],
                   springs=[GroundSpring(0.01, 100.0, 3.0)], oscillators=[Oscillator(0.3, 0.002, 1e3)])
    modal = modal_analysis(fem)
    phi = modal.phi
    np.testing.assert_allclose(phi.T @ fem.M @ phi, np.eye(phi.shape[1]), atol=1e-9)
    np.testing.assert_allclose(phi.T @ fem.K @ phi, np.diag(modal.omega_rad_s**2),
                               atol=1e-9 * modal.omega_rad_s.max() ** 2)


def test_point_masses_off_node_give_exact_rigid_mass_and_inertia():
    # a Hermite element interpolates linear fields exactly, so the rigid-body mass and
    # inertia about the centre are exact (closed form) for masses anywhere
    beam = Beam()
    pms = [PointMass(0.037, 0.02), PointMass(0.311, 0.05)]
    fem = assemble(beam, 7, point_masses=pms)
    nodes = np.linspace(0, 0.5, 8)
    t = np.zeros(fem.n_dofs)
    t[0::2] = 1.0
    r = np.zeros(fem.n_dofs)
    r[0::2] = nodes - 0.25
    r[1::2] = 1.0
    M_total = beam.mass_kg + 0.07
    J = beam.mass_per_length_kg_m * 0.5**3 / 12 + 0.02 * (0.037 - 0.25) ** 2 + 0.05 * (0.311 - 0.25) ** 2
    assert t @ fem.M @ t == pytest.approx(M_total, rel=1e-12)
    assert r @ fem.M @ r == pytest.approx(J, rel=1e-12)


def test_single_spring_mass_oscillator_frequency():
    # rigid beam limit: a very stiff beam on one spring at its centre -> sqrt(k/M)
    beam = Beam(BeamGeometry(0.5, 0.02, 0.05))
    k = 500.0
    fem = assemble(beam, 4, springs=[GroundSpring(0.25, k)])
    f = modal_analysis(fem).freqs_hz
    # the beam's own flexibility (first flexible mode ~1 kHz) lowers it by ~(f/f_flex)^2
    assert f[1] == pytest.approx(math.sqrt(k / beam.mass_kg) / (2 * math.pi), rel=1e-5)


def test_position_outside_beam_raises():
    fem = assemble(Beam(), 4)
    with pytest.raises(DataError, match="outside the beam"):
        fem.displacement_row(0.51)
    with pytest.raises(DataError, match="outside the beam"):
        assemble(Beam(), 4, point_masses=[PointMass(-0.01, 0.01)])


def test_engineer_model_structure_and_modes():
    G = engineer_model()
    assert G.dt == 0
    assert list(G.input_labels) == ["u"]
    assert list(G.output_labels) == ["z", "y"]
    f = np.sort(np.abs(G.poles()))[::2] / (2 * math.pi)
    # translational modes of the thesis (Sec. 2.3): 4-5 Hz, 35, 185, 430 Hz (5 %)
    assert 4.0 <= f[0] <= 5.0
    np.testing.assert_allclose(f[1:], [35.0, 185.0, 430.0], rtol=0.05)
    allf = engineer_modes_hz()
    # hidden rotational modes: the coarse 12-element model is within 10 % (the twin, 5 %)
    np.testing.assert_allclose(allf[[1, 3, 5]], [10.0, 100.0, 330.0], rtol=0.10)
    gy = abs(G(2j * math.pi * 1.0)[1, 0])
    assert 1e-4 <= gy <= 1e-3
