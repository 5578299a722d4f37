"""D-K iteration on a published problem, its bookkeeping, and the error cases."""

from __future__ import annotations

import dataclasses
import itertools
import math

import control
import numpy as np
import pytest
import sp_distillation as sp

from inferctl.errors import ConvergenceError, DataError, ShapeError
from inferctl.lti import lft
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hinf_norm
from inferctl.robust import dk as dkm
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.dk import DKOptions, closed_loop_response, dk_iteration, scaled_plant
from inferctl.robust.dscale_fit import fit_dscale
from inferctl.robust.mu_upper import mu_upper_bound

GRID = tuple(np.logspace(-3, 3, 61))


@pytest.fixture(scope="module")
def sp_result():  # type: ignore[no-untyped-def]
    P, st = sp.plant()
    # S&P's K-steps are at the optimal gamma: the edge of the bracket (kstep_suboptimal = 1)
    return P, st, dk_iteration(P, st, DKOptions(omega_rad_s=GRID, max_iter=4, kstep_suboptimal=1.0))


def test_skogestad_table_8_2_within_5_percent(sp_result) -> None:  # type: ignore[no-untyped-def]
    # S&P 2005 Table 8.2: peak mu 1.019 after three D-K iterations (reference in sp_distillation)
    P, st, res = sp_result
    K, mu_peak, info = res
    assert mu_peak == pytest.approx(sp.REFERENCE_PEAK_MU, rel=0.05)
    # first iteration: the H-infinity controller of the unscaled problem, S&P: gamma = 1.1823
    assert info.iterations[0].gamma == pytest.approx(1.1823, rel=0.01)
    # the returned peak is that of the returned controller, recomputed independently
    M = closed_loop_response(P, K, np.asarray(GRID))
    assert mu_upper_bound(M, st).peak == pytest.approx(mu_peak, rel=1e-6)


def test_returned_peak_never_increases(sp_result) -> None:  # type: ignore[no-untyped-def]
    _, _, res = sp_result
    peaks = res.info.best_peaks
    assert all(b <= a for a, b in itertools.pairwise(peaks))
    assert res.mu_peak == min(it.mu_peak for it in res.info.iterations)
    assert res.info.stop_reason


def test_stop_reasons() -> None:
    P, st = sp.plant()
    r = dk_iteration(P, st, DKOptions(omega_rad_s=GRID, max_iter=3, rel_tol=0.5))
    assert r.info.stop_reason.startswith("converged")
    # a D-step that cannot help (order-0 scales): the iteration stalls and keeps the best
    r = dk_iteration(P, st, DKOptions(omega_rad_s=GRID, max_iter=6, max_order=0, max_stall=1,
                                      rel_tol=0.0))
    assert r.info.stop_reason.startswith(("stalled", "max_iter", "converged"))
    assert r.mu_peak == min(it.mu_peak for it in r.info.iterations)


def test_scaled_plant_is_d_m_dinv() -> None:
    # scaled plant with the fitted D's: F_l(P_s, K) = D_L F_l(P, K) D_R^{-1} (identity on a grid)
    P, st = sp.plant()
    w = np.logspace(-2, 2, 30)
    d = 1.0 + 3.0 * w / (1 + w)
    f = fit_dscale(w, d, P.timebase, max_order=2)
    Ps = scaled_plant(P, st, {2: f}, 1.0)
    K = control.ss([[-1.0]], np.ones((1, 2)), np.ones((2, 1)), np.zeros((2, 2))) * 0.01
    M = closed_loop_response(P, K, w)
    Ms = closed_loop_response(Ps, K, w)
    dv = np.asarray(f.sys(1j * w)).reshape(-1)
    ref = M.copy()
    ref[:, 2:, :] *= dv[:, None, None]
    ref[:, :, 2:] /= dv[:, None, None]
    np.testing.assert_allclose(Ms, ref, rtol=1e-9, atol=1e-12)


def _unstable_plant(w_i: float) -> tuple[GeneralizedPlant, BlockStructure]:
    # G = 1/(s - 1), input uncertainty W_I = w_i (constant), performance 0.1 (y + d), 0.01 u:
    # robust stability needs ||W_I T||_inf < 1, but ||T||_inf >= 1 for an unstable pole, so no
    # controller meets w_i >= 1 (closed form: best margin -> 1/w_i)
    A = np.array([[1.0]])
    B = np.array([[1.0, 0.0, 1.0]])  # inputs [u_Delta, d, u]
    C = np.array([[0.0], [0.1], [0.0], [-1.0]])  # outputs [y_Delta, z1, z2, v]
    D = np.array([[0, 0, w_i], [0, 0.1, 0], [0, 0, 0.01], [0, -1.0, 0]])
    P = GeneralizedPlant(control.ss(A, B, C, D), n_u=1, n_y=1)
    st = BlockStructure((full_block(1, fixed=True), full_block(2, 1)))
    return P, st


def test_skewed_synthesis_with_feasible_bound() -> None:
    P, st = _unstable_plant(0.5)
    _, mu_s, info = dk_iteration(P, st, DKOptions(n_freq=60, max_iter=4))
    assert info.skewed and math.isfinite(mu_s)
    assert info.iterations[info.best_iteration].rs_peak < 1.0


def test_uncertainty_bound_no_controller_meets() -> None:
    P, st = _unstable_plant(2.0)
    with pytest.raises(ConvergenceError, match=r"robust-stability margin 0\.\d+"):
        dk_iteration(P, st, DKOptions(n_freq=60, max_iter=3))


def test_structure_mismatch() -> None:
    P, _ = sp.plant()
    with pytest.raises(ShapeError, match="n_z=3"):
        dk_iteration(P, BlockStructure((full_block(1), full_block(2))))


def test_progress_reports_each_iteration_and_the_end() -> None:
    # the docstring's closed-form problem (mu = 2/sqrt|jw + 1|): one call per iteration with
    # (k + 1, max_iter), then (max_iter, max_iter) at the stop; the result is the same as without
    D = [[0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 1, 0]]
    sys = control.ss([[-1.0]], [[0.0, 4.0, 0.0]], [[1.0], [0.0], [0.0], [0.0]], D)
    P = GeneralizedPlant(sys, n_u=1, n_y=1)
    st = BlockStructure((full_block(1), full_block(2, 1)))
    opt = DKOptions(omega_rad_s=tuple(np.logspace(-2, 2, 21)), max_iter=3)
    calls: list[tuple[float, float]] = []
    res = dk_iteration(P, st, opt, progress=lambda d, t: calls.append((d, t)))
    n_it = len(res.info.iterations)
    assert calls[:n_it] == [(float(k + 1), 3.0) for k in range(n_it)]
    assert calls[-1] == (3.0, 3.0)
    assert res.mu_peak == dk_iteration(P, st, opt).mu_peak


def test_recertified_kstep_level_is_a_checked_norm_bound() -> None:
    """A K-step certificate is moved to ``h (1 + 1e-6)``, ``h`` the achieved norm.

    Reference: the H-infinity norm of the loop scaled at the new level, recomputed here with
    the same D-scales (Hamiltonian method, relative accuracy 1e-10), must be at most that level
    (the certificate of ``inferctl.robust.certify``); a norm at or below its level is kept.
    """
    P, st = _unstable_plant(0.5)
    K, _, info = dk_iteration(P, st, DKOptions(n_freq=60, max_iter=3))
    it = info.iterations[info.best_iteration]
    fits = info.best_kstep_fits
    h = it.kstep_norm
    assert math.isfinite(h)
    same = dkm._recertify(P, st, fits, dataclasses.replace(it, kstep_level=h * (1 + 1e-9)), K)
    assert same.kstep_level == h * (1 + 1e-9)
    low = dataclasses.replace(it, kstep_level=h * (1 - 2e-7))  # the other kernel's case
    out = dkm._recertify(P, st, fits, low, K)
    assert out.kstep_level == pytest.approx(h * (1 + dkm.RECERTIFY_MARGIN), rel=1e-12)
    again = hinf_norm(lft.lft_lower(scaled_plant(P, st, fits, out.kstep_level), K))
    assert again.value <= out.kstep_level * (1 + 1e-10)
    assert out.kstep_norm == pytest.approx(again.value, rel=1e-9)
    # a level far above the norm: certified at the norm's level instead (the other case)
    high = dkm._recertify(P, st, fits, dataclasses.replace(it, kstep_level=h * 1.001), K)
    assert high.kstep_level == pytest.approx(h * (1 + dkm.RECERTIFY_MARGIN), rel=1e-12)
    again = hinf_norm(lft.lft_lower(scaled_plant(P, st, fits, high.kstep_level), K))
    assert again.value <= high.kstep_level * (1 + 1e-10)


def test_probe_at_dc_moves_to_half_the_lowest_line() -> None:
    # a continuous peak found at 2.7e-13 rad/s (numerically DC, where a loop with integral
    # action is singular) must not become a grid line; inside the grid a probe is kept as is
    om = np.array([0.1, 1.0, 10.0])
    assert dkm._inside(2.7e-13, om) == 0.05
    assert dkm._inside(0.0, om) == 0.05
    assert dkm._inside(0.5, om) == 0.5
    assert 10.0 < dkm._inside(20.0, om) < 20.0


def test_a_later_iteration_replaces_the_kept_one_only_beyond_the_margin():
    """The kept-iteration rule (``robust.dk._better``): peaks that tie to rounding (up to 1.2e-6
    apart between two BLAS kernels on the same records) keep the earlier iteration; a lower peak by
    more than ``BEST_MARGIN`` replaces it; a finite peak beats an infinite one, and between two
    infinite peaks the robust-stability margin decides, as before."""
    BEST_MARGIN, _better = dkm.BEST_MARGIN, dkm._better
    kept = (6.2275761, 0.9)
    assert not _better((6.2275761 * (1 - 2e-7), 0.9), kept)
    assert not _better((6.2275761 * (1 - 0.5 * BEST_MARGIN), 0.9), kept)
    assert _better((6.2275761 * (1 - 2 * BEST_MARGIN), 0.9), kept)
    assert _better((7.0, 0.9), (math.inf, 0.5)) and not _better((math.inf, 0.5), (7.0, 0.9))
    assert _better((math.inf, 0.4), (math.inf, 0.5)) and not _better((math.inf, 0.6), (math.inf, 0.5))


def test_suboptimal_kstep_at_the_published_level() -> None:
    """K-steps at 5 % above the bracket (S&P 2005, Sec. 8.12.4, remark on the K-step: "a
    slightly sub-optimal controller, e.g. with gamma 5 % higher than gamma_min").

    References: the first K-step's level is 1.05 times S&P's gamma 1.1823 (bisection width
    1e-3 of the default K-step, so within 0.2 %); every iteration's mu peak is at most its
    K-step level (mu <= sigma_max(D M D^-1) <= the scaled H-infinity norm <= the level, eq.
    (7.4)); and the kept peak lies between Table 8.2's 1.019 (5 % below, the tolerance of the
    edge-case test above) and 1.05 times it (5 % above).
    """
    P, st = sp.plant()
    K, mu_peak, info = dk_iteration(P, st, DKOptions(omega_rad_s=GRID, max_iter=4,
                                                     kstep_suboptimal=1.05))
    assert info.iterations[0].gamma == pytest.approx(1.05 * 1.1823, rel=2e-3)
    for it in info.iterations:
        assert it.mu_peak <= it.gamma * (1 + 1e-6)
    assert (1 - 0.05) * sp.REFERENCE_PEAK_MU <= mu_peak <= 1.05 * sp.REFERENCE_PEAK_MU * 1.05
    M = closed_loop_response(P, K, np.asarray(GRID))
    assert mu_upper_bound(M, st).peak == pytest.approx(mu_peak, rel=1e-6)


@pytest.mark.parametrize("bad", [0.99, 2.5, math.nan])
def test_kstep_suboptimal_out_of_range_is_refused(bad: float) -> None:
    P, st = sp.plant()
    with pytest.raises(DataError, match="kstep_suboptimal"):
        dk_iteration(P, st, DKOptions(omega_rad_s=GRID, kstep_suboptimal=bad))
