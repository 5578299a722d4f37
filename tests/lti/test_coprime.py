"""Coprime factorizations (thesis Def. 4.1-4.3, eq. (3.6)).

References: closed forms for ``G = 1/s`` and ``G = 1/(s + a)`` (solve the scalar Riccati
equation by hand: ``Y = sqrt(a^2 + 1) - a``); the identities of the definitions themselves
(Bezout, co-inner, ``G = N M^{-1}``) evaluated on a grid; invariance of normalized factors
under the Tustin map (it maps the imaginary axis onto the unit circle and stable onto
stable, so normalized factors map onto normalized factors up to a constant unitary) with
python-control's ``c2d`` as the independent discretizer; the McFarlane-Glover Hankel-norm
formula ``||[N~ M~]||_H^2 = lambda_max(XY) / (1 + lambda_max(XY))`` (Glover-McFarlane 1989)
with slycot Hankel singular values as oracle.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from inferctl.errors import AssumptionError
from inferctl.lti.coprime import coinner_lcf, normalized_lcf, normalized_rcf
from inferctl.lti.coprime_checks import bezout_residual, factorization_residual, is_coinner, is_inner
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.smith import hankel_singular_values
from inferctl.lti.ssops import is_stable, make_ss, ss_data
from inferctl.lti.timebase import timebase_of

TS = 1e-3
TOL = 1e-9


def rand_ss(rng: np.random.Generator, n: int, p: int, m: int, dt: float, *, integrator: bool):
    """Random (stable or unstable) system; ``integrator`` puts a pole at s=0 / z=1."""
    A = rng.standard_normal((n, n))
    if dt:
        A = A / max(np.abs(np.linalg.eigvals(A))) * rng.uniform(0.5, 1.3)
    if integrator:
        A[0, :] = 0.0
        A[0, 0] = 1.0 if dt else 0.0
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = 0.5 * rng.standard_normal((p, m))
    return control.ss(A, B, C, D, dt)


def grid(dt: float) -> np.ndarray:
    return np.linspace(0.3, 0.99 * np.pi / TS, 61) if dt else np.logspace(-2, 3, 61)


def well_conditioned(*mats) -> bool:
    """Skip nearly hidden unstable modes: there the Riccati solution is huge (||Y|| ~ 1e8 for an
    observability singular value ~ 3e-3) and only ~eps*||Y|| accuracy is attainable."""
    return all(np.linalg.norm(x) < 1e4 for x in mats)


def stacked(a, b, axis: int) -> np.ndarray:
    return np.concatenate([a.data, b.data], axis=axis)


# ----------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("a", [0.0, 0.5, 2.0, -1.0, -3.0])
def test_normalized_factors_first_order_closed_form(a: float) -> None:
    # G = 1/(s + a): N = 1/(s + r), M = (s + a)/(s + r), r = sqrt(a^2 + 1)  (a = 0: G = 1/s)
    G = control.ss(-a, 1.0, 1.0, 0.0)
    w = np.logspace(-3, 3, 41)
    s = 1j * w
    r = np.sqrt(a * a + 1)
    N_ref, M_ref = 1 / (s + r), (s + a) / (s + r)
    for fac in (normalized_lcf(G), normalized_rcf(G)):
        resp = fac.response(w)
        assert np.max(np.abs(resp.N.data[:, 0, 0] - N_ref)) < 1e-12
        assert np.max(np.abs(resp.M.data[:, 0, 0] - M_ref)) < 1e-12


def test_hankel_norm_of_normalized_lcf_of_integrator() -> None:
    # G = 1/s: [N~ M~] = [1/(s+1), s/(s+1)]; Gramians P = 1, Q = 1/2 -> ||.||_H^2 = 1/2,
    # so gamma_opt of eq. (3.6) is sqrt(2) (known result for the integrator).
    fac = normalized_lcf(control.ss(0.0, 1.0, 1.0, 0.0))
    NM = make_ss(*_hstack(fac.N, fac.M))
    h = hankel_singular_values(NM)[0]
    assert h**2 == pytest.approx(0.5, abs=1e-12)
    assert (1 - h**2) ** -0.5 == pytest.approx(np.sqrt(2), abs=1e-12)


def _hstack(N, M):
    A, B1, C, D1 = ss_data(N)
    _, B2, _, D2 = ss_data(M)
    return A, np.hstack([B1, B2]), C, np.hstack([D1, D2]), timebase_of(N)


def test_hankel_norm_formula_mimo_against_slycot() -> None:
    pytest.importorskip("slycot")
    rng = np.random.default_rng(7)
    G = rand_ss(rng, 5, 2, 2, 0.0, integrator=True)
    G = control.ss(G.A, G.B, G.C, np.zeros((2, 2)))  # strictly proper: McFarlane-Glover form
    left, right = normalized_lcf(G), normalized_rcf(G)
    lam = max(np.linalg.eigvals(right.X @ left.Y).real)
    NM = make_ss(*_hstack(left.N, left.M))
    h_ours = hankel_singular_values(NM)[0]
    h_slycot = control.hsvd(NM)[0]
    assert h_ours == pytest.approx(h_slycot, rel=1e-9)
    assert h_ours**2 == pytest.approx(lam / (1 + lam), rel=1e-9)


# ----------------------------------------------------------------------------- properties
seeds = st.integers(0, 2**32 - 1)
dts = st.sampled_from([0.0, TS])


@settings(max_examples=25, deadline=None)
@given(seed=seeds, dt=dts, integrator=st.booleans())
def test_normalized_lcf_properties(seed: int, dt: float, integrator: bool) -> None:
    rng = np.random.default_rng(seed)
    n, p, m = int(rng.integers(1, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    G = rand_ss(rng, n, p, m, dt, integrator=integrator)
    fac = normalized_lcf(G, bezout=True)
    assume(well_conditioned(fac.Y, fac.F))
    w = grid(dt)
    r = fac.response(w)
    assert is_stable(fac.N) and is_stable(fac.M) and is_stable(fac.U) and is_stable(fac.V)
    assert is_coinner(r.N.with_data(stacked(r.N, r.M, 2)), tol=TOL)  # [N~ M~] co-inner
    assert bezout_residual(fac, w, tol=TOL)  # M~ V + N~ U = I  (Def. 4.1)
    assert factorization_residual(fac, G, w, tol=1e-8)  # G = M~^{-1} N~  (Def. 4.2)


@settings(max_examples=25, deadline=None)
@given(seed=seeds, dt=dts, integrator=st.booleans())
def test_normalized_rcf_properties(seed: int, dt: float, integrator: bool) -> None:
    rng = np.random.default_rng(seed)
    n, p, m = int(rng.integers(1, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    G = rand_ss(rng, n, p, m, dt, integrator=integrator)
    fac = normalized_rcf(G, bezout=True)
    assume(well_conditioned(fac.X, fac.L))
    w = grid(dt)
    r = fac.response(w)
    assert is_stable(fac.N) and is_stable(fac.M)
    assert is_inner(r.N.with_data(stacked(r.N, r.M, 1)), tol=TOL)  # [N; M]~[N; M] = I
    assert bezout_residual(fac, w, tol=TOL)  # V M + U N = I
    assert factorization_residual(fac, G, w, tol=1e-8)  # G = N M^{-1}


@settings(max_examples=25, deadline=None)
@given(seed=seeds, dt=dts, integrator=st.booleans())
def test_coinner_lcf_properties(seed: int, dt: float, integrator: bool) -> None:
    rng = np.random.default_rng(seed)
    n, p = int(rng.integers(1, 5)), int(rng.integers(1, 3))
    m = p + int(rng.integers(0, 3))
    H = rand_ss(rng, n, p, m, dt, integrator=integrator)
    Dh = np.asarray(H.D)
    Dh[:, -p:] += np.eye(p)  # full row rank feedthrough (like the V1 = I channel)
    H = control.ss(H.A, H.B, H.C, Dh, dt)
    fac = coinner_lcf(H, bezout=True)
    assume(well_conditioned(fac.Y, fac.F))
    w = grid(dt)
    assert is_stable(fac.N) and is_stable(fac.M)
    assert is_coinner(fac.N, w, tol=TOL)  # Def. 4.3
    assert bezout_residual(fac, w, tol=TOL)
    assert factorization_residual(fac, H, w, tol=1e-8)


@settings(max_examples=15, deadline=None)
@given(seed=seeds, dt=dts)
def test_coinner_of_G_and_identity_is_normalized_lcf(seed: int, dt: float) -> None:
    rng = np.random.default_rng(seed)
    G = rand_ss(rng, 3, 1, 2, dt, integrator=True)
    A, B, C, D = ss_data(G)
    H = control.ss(A, np.hstack([B, np.zeros((3, 1))]), C, np.hstack([D, np.eye(1)]), dt)
    w = grid(dt)
    ci, nl = coinner_lcf(H).response(w), normalized_lcf(G).response(w)
    assert np.max(np.abs(ci.N.data - stacked(nl.N, nl.M, 2))) < 1e-10
    assert np.max(np.abs(ci.M.data - nl.M.data)) < 1e-10


@settings(max_examples=15, deadline=None)
@given(seed=seeds)
def test_discrete_normalized_factors_are_tustin_of_continuous(seed: int) -> None:
    rng = np.random.default_rng(seed)
    Gc = rand_ss(rng, 3, 2, 1, 0.0, integrator=True)
    Gd = control.c2d(Gc, TS, "tustin")
    wd = np.linspace(1.0, 0.9 * np.pi / TS, 40)
    wc = 2 / TS * np.tan(wd * TS / 2)  # Tustin frequency warping
    fc, fd = normalized_lcf(Gc).response(wc), normalized_lcf(Gd).response(wd)
    Xc, Xd = stacked(fc.N, fc.M, 2), stacked(fd.N, fd.M, 2)
    Q = Xd @ np.conj(np.swapaxes(Xc, 1, 2))  # must be one constant unitary matrix
    assert np.max(np.abs(Q - Q[0])) < 1e-8
    assert np.max(np.abs(Q[0] @ Q[0].conj().T - np.eye(2))) < 1e-8
    assert np.max(np.abs(Q[0] @ Xc - Xd)) < 1e-8


# ----------------------------------------------------------------------------- project case
def pi_lead_row(dt: float, beta1: float = 1.25):
    """H = [beta1 K, K, 1] for a lead-lag + integrator + roll-off controller (thesis eq. 4.19)."""
    s = control.tf("s")
    wz, wp, wi, wr = (2 * np.pi * f for f in (3.67, 77.0, 2.75, 121.0))
    K = control.ss(1e4 * (s / wz + 1) / (s / wp + 1) * (s + wi) / s / (s / wr + 1))
    if dt:
        K = control.c2d(K, dt, "tustin")
    A, B, C, D = ss_data(K)
    H = control.ss(A, B @ [[beta1, 1.0, 0.0]], C, np.hstack([beta1 * D, D, [[1.0]]]), K.dt)
    return K, H


@pytest.mark.parametrize("dt", [0.0, TS])
def test_coinner_lcf_project_row(dt: float) -> None:
    K, H = pi_lead_row(dt)
    assert np.min(np.abs(np.linalg.eigvals(np.asarray(K.A)) - (1.0 if dt else 0.0))) < 1e-12
    fac = coinner_lcf(H, bezout=True)
    w = np.linspace(0.5, 0.99 * np.pi / TS, 400) if dt else np.logspace(-1, 4, 400)
    assert is_stable(fac.M) and is_stable(fac.N)
    assert is_coinner(fac.N, w, tol=TOL)
    assert factorization_residual(fac, H, w, tol=1e-9)
    assert bezout_residual(fac, w, tol=TOL)
    # spectral factor: |M|^2 (|beta1 K|^2 + |K|^2 + 1) = 1 on the grid
    m = fac.response(w).M.data[:, 0, 0]
    k = FrequencyResponse.from_system(K, w).data[:, 0, 0]
    assert (
        np.max(np.abs(np.abs(m) ** 2 * (1.25**2 * np.abs(k) ** 2 + np.abs(k) ** 2 + 1) - 1)) < 1e-9
    )
    # M vanishes at the integrator: |M| ~ 1/|K| at low frequency
    assert abs(m[0]) < 1e-2


def test_minimal_option_on_stacked_copies() -> None:
    K, _ = pi_lead_row(0.0)
    A, B, C, D = ss_data(K)
    Z = np.zeros_like(B)
    H = control.ss(
        np.block([[A, np.zeros_like(A)], [np.zeros_like(A), A]]),
        np.block([[1.25 * B, Z, Z], [Z, B, Z]]),
        np.hstack([C, C]),
        np.hstack([1.25 * D, D, [[1.0]]]),
    )
    assert H.nstates == 2 * K.nstates
    fac = coinner_lcf(H, minimal=True)
    assert fac.N.nstates == K.nstates
    w = np.logspace(-1, 4, 50)
    assert is_coinner(fac.N, w, tol=TOL)
    assert factorization_residual(fac, H, w, tol=1e-9)


# ----------------------------------------------------------------------------- errors
def test_errors_name_the_assumption() -> None:
    H = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]])
    with pytest.raises(AssumptionError) as e:
        coinner_lcf(H)
    assert e.value.condition == "rank D"
    # unstable mode not controllable from the input
    G = control.ss(np.diag([1.0, -1.0]), [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    with pytest.raises(AssumptionError) as e:
        normalized_rcf(G)
    assert e.value.condition == "stabilizable"
    with pytest.raises(AssumptionError) as e:
        normalized_lcf(control.ss(np.diag([1.0, -1.0]), [[1.0], [1.0]], [[0.0, 1.0]], [[0.0]]))
    assert e.value.condition == "detectable"
