r"""State-space interconnections of the dual-Youla model set (thesis eq. 6.25, 6.26, Fig. 6.3).

Two realizations, both feed-forward (no factor is inverted, every state appears once per copy
of a subsystem, so stable pieces give a stable interconnection):

* :func:`uncertain_plant` -- the open-loop model set as an upper LFT for synthesis,
  ``[Gz; Gy](Delta) = F_u(Q, diag(Delta_z, Delta_u))``.  With the latent signal
  ``v = D^{-1} u'`` one has ``u' = u + Nk w_u`` and (because ``D^{-1} = Dk + Nk Gy`` by eq. 4.8)::

      v_z = v_u = (Dk + Nk Gy) u'
      z   = w_z + Gz u'
      y   = Dk w_u + Gy u'

  inputs ``[w_z, w_u, u]``, outputs ``[v_z, v_u, z, y]``, and ``w = Delta v`` closes the loop.
* :func:`weighted_interconnection` -- ``M_hat`` of eq. (6.26) with the identification weights:
  inputs ``[w_z, w_u, r_z, r_y, r_u]``, outputs ``[v_z, v_u, z, y, u]`` (the last three weighted by
  ``W``).  Its top rows are the co-inner row ``Ne = Dk [beta1 K, K, 1]`` because
  ``(D + K Ny)^{-1} = Dk`` for the normalized factors; its upper-left block is zero.
"""

from __future__ import annotations

import control
import numpy as np

from inferctl.lti.lft import lft_upper
from inferctl.lti.ssops import as_statespace
from inferctl.validate._chain import Chain
from inferctl.validate.youla import DualYoula

__all__ = ["plant_from_delta_ss", "uncertain_plant", "uncertain_plant_weighted",
           "weighted_interconnection"]


def _lft_form(dy: DualYoula, w_z: object | None, w_u: object | None) -> control.StateSpace:
    """``Q`` of :func:`uncertain_plant`, optionally with weights on the perturbation inputs."""
    ch = Chain(3, dy.dt)
    wz_in, wu_in, u = ch.input(0), ch.input(1), ch.input(2)
    nk_w = ch.feed(dy.Nk, wu_in, "Nk")
    u1 = ch.combine((1.0, u), (1.0, nk_w))  # u' = u + Nk w_u
    g = ch.feed(dy.plant, u1, "plant")
    gz = ch.combine((np.array([[1.0, 0.0]]), g))
    gy = ch.combine((np.array([[0.0, 1.0]]), g))
    v = ch.combine((1.0, ch.feed(dy.Dk, u1, "Dk")), (1.0, ch.feed(dy.Nk, gy, "Nk")))  # D^{-1} u'
    vz = v if w_z is None else ch.feed(w_z, v, "W_z")
    vu = v if w_u is None else ch.feed(w_u, v, "W_u")
    y = ch.combine((1.0, ch.feed(dy.Dk, wu_in, "Dk")), (1.0, gy))
    z = ch.combine((1.0, wz_in), (1.0, gz))
    return ch.system(ch.vstack(vz, vu, z, y), inputs=["w_z", "w_u", "u"],
                     outputs=["v_z", "v_u", "z", "y"])


def uncertain_plant(dy: DualYoula) -> control.StateSpace:
    """Upper-LFT form ``Q`` of the model set (6.25): ``F_u(Q, diag(Delta_z, Delta_u))`` is the plant.

    Parameters
    ----------
    dy : DualYoula
        The parametrization (coordinates of ``dy.plant``: shaped for the identified model).

    Returns
    -------
    control.StateSpace
        Inputs ``["w_z", "w_u", "u"]``, outputs ``["v_z", "v_u", "z", "y"]``; stable when the
        nominal model and the controller factors are (the model's own poles are kept).
    """
    return _lft_form(dy, None, None)


def uncertain_plant_weighted(dy: DualYoula, w_z: object, w_u: object) -> control.StateSpace:
    """Upper-LFT form of the model set with the overbounds absorbed (``Delta = W Delta_bar``).

    Parameters
    ----------
    dy : DualYoula
        The parametrization.
    w_z, w_u : control.StateSpace or control.TransferFunction
        Stable SISO overbounds ``W_z``, ``W_u`` in the time base of ``dy.plant`` (e.g.
        ``ValidationResult.overbound_z.weight``).

    Returns
    -------
    control.StateSpace
        Inputs ``["w_z", "w_u", "u"]``, outputs ``["v_z", "v_u", "z", "y"]`` with the weights on
        the perturbation inputs ``v``: ``F_u(Q_W, diag(Delta_bar_z, Delta_bar_u))`` is the plant
        of the set for ``Delta_z = W_z Delta_bar_z``, ``Delta_u = W_u Delta_bar_u`` (SISO
        blocks commute with their weights).
    """
    return _lft_form(dy, w_z, w_u)


def plant_from_delta_ss(dy: DualYoula, delta_z: object, delta_u: object) -> control.StateSpace:
    """State-space plant of the model set for stable perturbations (eq. 6.25), ``u -> [z, y]``.

    Parameters
    ----------
    dy : DualYoula
        The parametrization.
    delta_z, delta_u : control.StateSpace or control.TransferFunction
        SISO perturbations in the time base of ``dy.plant``.

    Returns
    -------
    control.StateSpace
        ``F_u(Q, diag(Delta_z, Delta_u))`` with ``Q`` from :func:`uncertain_plant`.
    """
    dz = as_statespace(delta_z, "delta_z")
    du = as_statespace(delta_u, "delta_u")
    delta = control.append(dz, du)
    return lft_upper(uncertain_plant(dy), delta, n_u=1, n_y=2)


def weighted_interconnection(dy: DualYoula) -> control.StateSpace:
    """``M_hat`` of eq. (6.26): the weighted closed loop of the model set with ``K_exp``.

    Parameters
    ----------
    dy : DualYoula
        The parametrization (its ``W`` and ``beta1`` are the identification weights).

    Returns
    -------
    control.StateSpace
        Inputs ``["w_z", "w_u", "r_z", "r_y", "r_u"]``, outputs ``["v_z", "v_u", "z", "y",
        "u"]``.  Blocks: ``[[0, 0, Ne], [0, 0, Ne], [W e_z, W [0; Dk; -Nk], W [Nz; Ny; D] Ne]]``;
        closing ``w = diag(Delta_z, Delta_u) v`` gives the weighted closed loop
        ``W [Gz; Gy; 1] (1 + K Gy)^{-1} [beta1 K, K, 1]`` of the perturbed plant (6.41-6.45).
    """
    ch = Chain(5, dy.dt)
    w_z, w_u, r = ch.input(0), ch.input(1), ch.input(2, 3, 4)
    v = ch.feed(dy.Ne, r, "Ne")
    f = ch.feed(dy.factors, v, "factors")  # [Nz; Ny; D] Ne r
    dk_w = ch.feed(dy.Dk, w_u, "Dk")
    nk_w = ch.feed(dy.Nk, w_u, "Nk")
    out = ch.combine(
        (1.0, f),
        (np.array([[1.0], [0.0], [0.0]]), w_z),
        (np.array([[0.0], [1.0], [0.0]]), dk_w),
        (np.array([[0.0], [0.0], [-1.0]]), nk_w),
    )
    weighted = ch.combine((dy.W, out))
    return ch.system(ch.vstack(v, v, weighted), inputs=["w_z", "w_u", "r_z", "r_y", "r_u"],
                     outputs=["v_z", "v_u", "z", "y", "u"])
