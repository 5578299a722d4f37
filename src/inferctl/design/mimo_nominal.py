"""MIMO criteria ``J4``, ``J9`` and the nominal designs ``K4_NP``, ``K9_NP`` (issue 20 item 4).

``J4 = ||F_l(P4, K_s)||_inf`` and ``J9 = ||F_l(P9, K_s)||_inf`` (thesis eq. 3.5, 3.14) of the
plants of :mod:`inferctl.design.mimo_problems`, evaluated two independent ways:

* on a model: the lower LFT in state space, internal stability from its state matrix, the exact
  norm by :func:`inferctl.lti.norms.hinf_norm`;
* on FRF data (e.g. the twin's exact FRF): the closed-loop formulas per frequency, largest
  singular value over the grid (no realization)::

      J4: [Gy W1; I] S_i [K_s  I],                                S_i = (I + K_s Gy W1)^{-1},
      J9: W ([alpha Gz W1; Gy W1; I] S_i [K_s1 K_s2 I] - diag(alpha Tr I, 0, 0)) V,
                                                                    S_i = (I + K_s2 Gy W1)^{-1}.

The SISO criteria (:mod:`inferctl.design.criteria`) compare the feedback-only ``K4_NP`` with
``K1 = K2``; with ``q != p`` that is not defined, so ``J9(K4_NP)`` here feeds the reference to
``y`` through a static map ``L`` (``p x q``), ``K_s = [K4_s L, K4_s]``:
``L = Re Gy(0) (Re Gz(0))^+``, the ``y`` of the minimum-norm static input that puts ``z`` at
``r_z`` (for the SISO thesis loop ``L = Gy(0)/Gz(0)``, close to the thesis's 1).

:func:`design_nominal_mimo` synthesizes both controllers with
:func:`inferctl.design.hinfsyn.hinfsyn` (the DGKF/Riccati formulas of App. A, valid for any
numbers of signals) and returns ``K = W1 K_s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import Criterion
from inferctl.design.hinfsyn import HinfSynthesisResult, hinfsyn
from inferctl.design.mimo_problems import (
    mimo_final_controller,
    mimo_four_block_plant,
    mimo_nine_block_plant,
)
from inferctl.design.mimo_weights import MimoWeights
from inferctl.design.problems import as_ss
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm
from inferctl.lti.ssops import ss_data
from inferctl.lti.stability import stability_of_matrix
from inferctl.lti.timebase import Discrete, TimeBase, timebase_of

__all__ = ["MimoCriteria", "MimoNominalDesign", "design_nominal_mimo", "mimo_J4", "mimo_J9",
           "reference_map"]


def _ts(tb: TimeBase) -> float | None:
    return tb.ts_s if isinstance(tb, Discrete) else None


def _sigma(data: NDArray[np.complex128]) -> NDArray[np.float64]:
    return np.asarray(np.linalg.svd(data, compute_uv=False)[:, 0], dtype=float)


def _criterion_ss(P: GeneralizedPlant, K_s: control.StateSpace,
                  omega: NDArray[np.float64] | None) -> Criterion:
    cl = lft_lower(P, K_s)
    assert isinstance(cl, control.StateSpace)
    tb = timebase_of(cl)
    if omega is None:
        hi = tb.nyquist_rad_s * (1 - 1e-9) if isinstance(tb, Discrete) else 2 * np.pi * 1e4
        omega = np.geomspace(2 * np.pi * 0.01, hi, 2000)
    om = np.asarray(omega, dtype=float)
    if not stability_of_matrix(ss_data(cl)[0], tb, margin=1e-9).stable:
        return Criterion(float("inf"), float("nan"), om / (2 * np.pi), np.full(om.size, np.inf),
                         "unstable", False)
    sig = _sigma(np.asarray(FrequencyResponse.from_system(cl, om).data))
    res = hinf_norm(cl)
    return Criterion(float(res.value), float(res.peak_hz), om / (2 * np.pi), sig, "hinf_norm")


def _frd(G: FrequencyResponse, K_s: control.LTI, weights: MimoWeights, n_k_in: int
         ) -> tuple[NDArray, NDArray, NDArray]:
    keep = G.omega_rad_s > 0
    om = G.omega_rad_s[keep]
    Ks = as_ss(K_s, "K_s")
    if (Ks.noutputs, Ks.ninputs) != (weights.n_inputs, n_k_in):
        raise ShapeError(f"K_s must be {weights.n_inputs}x{n_k_in}, got {Ks.noutputs}x{Ks.ninputs}")
    kd = np.asarray(FrequencyResponse.from_system(Ks, om).data)
    gs = np.asarray(G.data)[keep] @ weights.w1_freqresp(om, _ts(G.timebase))
    return om, gs, kd


def _from_data(om: NDArray, data: NDArray) -> Criterion:
    sig = _sigma(data)
    k = int(np.argmax(sig))
    return Criterion(float(sig[k]), float(om[k] / (2 * np.pi)), om / (2 * np.pi), sig, "frd")


def mimo_J4(G: control.LTI | FrequencyResponse, weights: MimoWeights, K_s: control.LTI, *,
            omega_rad_s: NDArray[np.float64] | None = None) -> Criterion:
    """Four-block criterion ``||[Gy W1; I] S_i [K_s I]||_inf`` (eq. 3.5) for vector signals.

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` or ``Gy`` (model or FRF, ``m`` inputs; the last ``p`` outputs are used).
    weights : MimoWeights
        ``W1``.
    K_s : control.LTI
        Shaped controller ``m x p`` (inputs ``e_y``).
    omega_rad_s : ndarray, optional
        Grid of the reported ``sigma_max`` (model path).

    Returns
    -------
    Criterion
        ``"hinf_norm"`` (model), ``"unstable"`` or ``"frd"`` (data, frequency 0 excluded).
    """
    p, m = weights.n_measured, weights.n_inputs
    if not isinstance(G, FrequencyResponse):
        P = mimo_four_block_plant(G, weights)
        return _criterion_ss(P, as_ss(K_s, "K_s", P.sys.dt), omega_rad_s)
    om, gs, kd = _frd(G, K_s, weights, p)
    gsy = gs[:, gs.shape[1] - p:, :]
    si = np.linalg.inv(np.eye(m)[None] + kd @ gsy)
    left = np.concatenate([gsy, np.broadcast_to(np.eye(m), (om.size, m, m))], axis=1)
    right = np.concatenate([kd, np.broadcast_to(np.eye(m), (om.size, m, m))], axis=2)
    return _from_data(om, left @ si @ right)


def mimo_J9(G: control.LTI | FrequencyResponse, weights: MimoWeights, K_s: control.LTI, *,
            n_z: int, omega_rad_s: NDArray[np.float64] | None = None) -> Criterion:
    """Nine-block criterion ``||W F_l(P9, K_s) V||_inf`` (eq. 3.13-3.14) for vector signals.

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` (``q + p`` by ``m``, model or FRF).
    weights : MimoWeights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.
    K_s : control.LTI
        Shaped controller ``m x (q + p)`` (inputs ``[r_z; e_y]``).
    n_z : int
        Number ``q`` of performance variables.
    omega_rad_s : ndarray, optional
        Grid of the reported ``sigma_max`` (model path).

    Returns
    -------
    Criterion
        ``"hinf_norm"`` (model), ``"unstable"`` or ``"frd"`` (data, frequency 0 excluded).
    """
    q, p, m = int(n_z), weights.n_measured, weights.n_inputs
    if not isinstance(G, FrequencyResponse):
        P = mimo_nine_block_plant(G, weights, n_z=q)
        return _criterion_ss(P, as_ss(K_s, "K_s", P.sys.dt), omega_rad_s)
    if G.shape != (q + p, m):
        raise ShapeError(f"G must be the (q + p) x m = {q + p}x{m} FRF [Gz; Gy], got {G.shape}")
    om, gs, kd = _frd(G, K_s, weights, q + p)
    n = om.size
    si = np.linalg.inv(np.eye(m)[None] + kd[:, :, q:] @ gs[:, q:, :])
    left = np.concatenate([weights.alpha * gs[:, :q], gs[:, q:],
                           np.broadcast_to(np.eye(m), (n, m, m))], axis=1)
    right = np.concatenate([kd, np.broadcast_to(np.eye(m), (n, m, m))], axis=2)
    data = left @ si @ right
    tr = weights.tr_freqresp(om, _ts(G.timebase))
    idx = np.arange(q)
    data[:, idx, idx] -= weights.alpha * tr[:, None]
    data = weights.W_matrix(q)[None] @ data @ weights.V_matrix(q)[None]
    return _from_data(om, data)


def reference_map(G: control.LTI, *, n_z: int) -> NDArray[np.float64]:
    """``L = Re Gy(0) (Re Gz(0))^+`` (``p x q``): the static ``y`` reference of ``r_z``.

    Parameters
    ----------
    G : control.LTI
        ``[Gz; Gy]`` (``q + p`` by ``m``) with a finite DC gain.
    n_z : int
        Number ``q`` of performance variables.

    Returns
    -------
    ndarray
        ``L``.

    Raises
    ------
    DataError
        If the DC gain is not finite.
    """
    Gss = as_ss(G, "G")
    g = np.asarray(Gss(timebase_of(Gss).point(0.0))).reshape(Gss.noutputs, Gss.ninputs)
    if not np.all(np.isfinite(g)):
        raise DataError("G has no finite DC gain; give the y reference map L yourself")
    q = int(n_z)
    return np.asarray(g.real[q:] @ np.linalg.pinv(g.real[:q]), dtype=float)


@dataclass(frozen=True)
class MimoCriteria:
    """The criteria of the two nominal designs on the design model (Table 5.1 for vectors).

    Attributes
    ----------
    J4_K4 : float
        ``J4`` of ``K4_NP``.
    J9_K4 : float
        ``J9`` of ``K4_NP`` with ``K_s = [K4_s L, K4_s]`` (module docstring).
    J9_K9 : float
        ``J9`` of ``K9_NP``.
    """

    J4_K4: float
    J9_K4: float
    J9_K9: float


@dataclass(frozen=True, eq=False)
class MimoNominalDesign:
    """Result of :func:`design_nominal_mimo`.

    Attributes
    ----------
    K4, K9 : control.StateSpace
        Final controllers ``W1 K_s``: ``K4`` is ``m x p`` (inputs ``e_y``), ``K9`` is
        ``m x (q + p)`` (inputs ``[r_z; e_y]``).
    K4_s, K9_s : control.StateSpace
        Shaped controllers from synthesis.
    K4_s9 : control.StateSpace
        ``[K4_s L, K4_s]``: ``K4_NP`` in the nine-block problem.
    reference_map : ndarray
        ``L`` (``p x q``).
    synthesis4, synthesis9 : HinfSynthesisResult
        The synthesis results (``gamma``, ``gamma_lower``, closed-loop poles).
    criteria : MimoCriteria
        ``J4``/``J9`` on the design model.
    weights : MimoWeights
    n_z : int
    """

    K4: control.StateSpace
    K9: control.StateSpace
    K4_s: control.StateSpace
    K9_s: control.StateSpace
    K4_s9: control.StateSpace
    reference_map: NDArray[np.float64]
    synthesis4: HinfSynthesisResult
    synthesis9: HinfSynthesisResult
    criteria: MimoCriteria
    weights: MimoWeights
    n_z: int


def _with_reference(K4_s: control.StateSpace, L: NDArray) -> control.StateSpace:
    A, B, C, D = ss_data(K4_s)
    return control.ss(A, np.hstack([B @ L, B]), C, np.hstack([D @ L, D]), K4_s.dt)


def design_nominal_mimo(G: control.StateSpace, weights: MimoWeights, *, n_z: int,
                        gamma_rel_tol: float = 1e-3,
                        reference: NDArray[np.float64] | None = None) -> MimoNominalDesign:
    """Synthesize ``K4_NP`` and ``K9_NP`` for a MIMO model ``G = [Gz; Gy]`` (Ch. 5 for vectors).

    Parameters
    ----------
    G : control.StateSpace
        ``u -> [z; y]``, ``q + p`` by ``m`` (continuous or discrete).
    weights : MimoWeights
        Weights (:func:`~inferctl.design.mimo_weights.mimo_weights_for_plant`).
    n_z : int
        Number ``q`` of performance variables.
    gamma_rel_tol : float
        Relative tolerance of the gamma bisection.
    reference : ndarray, optional
        ``L`` (``p x q``) for ``J9(K4_NP)`` (default :func:`reference_map` of ``G``).

    Returns
    -------
    MimoNominalDesign
        Controllers, synthesis results and criteria.
    """
    q = int(n_z)
    P4 = mimo_four_block_plant(G, weights)
    P9 = mimo_nine_block_plant(G, weights, n_z=q)
    r4 = hinfsyn(P4, gamma_rel_tol=gamma_rel_tol)
    r9 = hinfsyn(P9, gamma_rel_tol=gamma_rel_tol)
    L = reference_map(G, n_z=q) if reference is None else np.asarray(reference, dtype=float)
    if L.shape != (weights.n_measured, q):
        raise ShapeError(f"reference must be p x q = {weights.n_measured}x{q}, got {L.shape}")
    K4_s, K9_s = r4.controller, r9.controller
    K4_s9 = _with_reference(K4_s, L)
    crit = MimoCriteria(mimo_J4(G, weights, K4_s).value, mimo_J9(G, weights, K4_s9, n_z=q).value,
                        mimo_J9(G, weights, K9_s, n_z=q).value)
    return MimoNominalDesign(mimo_final_controller(K4_s, weights),
                             mimo_final_controller(K9_s, weights), K4_s, K9_s, K4_s9, L, r4, r9,
                             crit, weights, q)
