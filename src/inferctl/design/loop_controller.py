"""Any discrete LTI feedback controller as the controller in the loop of the experiments (issue 21).

The experiments of Ch. 4 and 6 run the plant in the loop ``u = -K y + r_u`` (``r_z = r_y = 0``).
The thesis puts ``K_exp`` of eq. (4.19) there (:class:`~inferctl.design.kexp.ExperimentalController`);
the iteration of identification and control (Sec. 4.1, Schrama 1992, de Callafon and Van den Hof
1997) puts the controller designed at the previous step there instead.  :class:`LoopController`
carries such a controller with the attributes the experiment, identification (eq. 4.4) and
validation stages read (``K_discrete``, ``K_continuous``, ``ts_s``), so they take either type.

A two-degree-of-freedom controller ``K = [K1, K2]`` on ``[r_z; e_y]`` (``u = K1 r_z + K2 e_y``,
``e_y = -y`` in the experiments: :func:`inferctl.design.criteria.closed_loop_rz` has
``S = 1/(1 + K2 Gy)``) enters the experiments with ``r_z = 0``: its loop part is ``K2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController
from inferctl.errors import DataError, ShapeError
from inferctl.experiment.loop_gain import ExcitationGain
from inferctl.lti.bilinear import d2c
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["InLoopController", "LoopController", "excitation_gain_of", "loop_controller",
           "two_dof_of"]


@dataclass(frozen=True, eq=False)
class LoopController:
    """A discrete SISO feedback controller in the loop ``u = -K y + r_u`` of the experiments.

    Attributes
    ----------
    K_discrete : control.StateSpace
        The controller at the plant's sampling time, ``e_y = -y -> u``.
    K_continuous : control.StateSpace
        Its continuous equivalent by the inverse Tustin map (``z = (a + s)/(a - s)``,
        ``a = 2/ts_s``, :func:`inferctl.lti.bilinear.d2c`): what the eq. (4.19) ``K_exp`` is to
        its Tustin discretization; used only to grade the loop on the continuous FEM model.
    ts_s : float
        Sampling time (s).
    label : str
        What the controller is (e.g. ``"K9_RP of step 0 (its e_y part K2)"``).
    excitation_gain : ExcitationGain or None
        Per-line factor on every experiment's ``r_u`` with this controller in the loop, so the
        plant input keeps the previous step's spectrum (:mod:`inferctl.experiment.loop_gain`);
        ``None``: the configured excitation.
    K_two_dof : control.StateSpace or None
        The whole two-degree-of-freedom controller ``[K1, K2]`` on ``[r_z; e_y]`` (1x2, the
        states of ``K_discrete`` shared) when the controller has a reference part; ``None`` for
        a one-degree-of-freedom controller.  The experiments run with ``r_z = 0``, so only
        ``K2`` is in the loop; the control-relevant criterion weights with both, as the
        nine-block design does (:func:`inferctl.identify.criterion_row`).
    """

    K_discrete: control.StateSpace
    K_continuous: control.StateSpace
    ts_s: float
    label: str
    excitation_gain: ExcitationGain | None = None
    K_two_dof: control.StateSpace | None = None


#: The controller in the loop of the experiments: eq. (4.19) ``K_exp`` or any other.
InLoopController = ExperimentalController | LoopController


def excitation_gain_of(k: InLoopController | None) -> ExcitationGain | None:
    """Return the excitation gain of the controller in the loop (``None`` for ``K_exp`` or none)."""
    return k.excitation_gain if isinstance(k, LoopController) else None


def two_dof_of(k: InLoopController | None) -> control.StateSpace | None:
    """Return the two-degree-of-freedom ``[K1, K2]`` of the controller in the loop, if it has one."""
    return k.K_two_dof if isinstance(k, LoopController) else None


def loop_controller(K: control.LTI, *, label: str,
                    excitation_gain: ExcitationGain | None = None) -> LoopController:
    """Return the loop part of a discrete controller as a :class:`LoopController`.

    Parameters
    ----------
    K : control.LTI
        Discrete-time controller: SISO ``e_y -> u``, or 1x2 ``[r_z; e_y] -> u`` (a
        two-degree-of-freedom ``[K1, K2]``), whose loop part ``K2`` (input 2) is taken.
    label : str
        What the controller is.
    excitation_gain : ExcitationGain, optional
        The excitation's per-line factor with it in the loop (:class:`LoopController`).

    Returns
    -------
    LoopController
        The loop part, with its continuous equivalent (and the whole ``[K1, K2]`` of a 1x2
        controller in ``K_two_dof``).

    Raises
    ------
    ShapeError
        For a controller that is neither 1x1 nor 1x2.
    DataError
        For a continuous-time controller, non-finite matrices, or a pole at ``z = -1`` (no
        continuous equivalent).

    Examples
    --------
    >>> import control
    >>> # [K1, K2] = [1 / (z - 0.5), (2 z - 1) / (z - 0.2)] = [1 / (z - 0.5), 2 - 0.6 / (z - 0.2)]
    >>> K = control.ss([[0.5, 0.0], [0.0, 0.2]], [[1.0, 0.0], [0.0, 1.0]], [[1.0, -0.6]],
    ...                [[0.0, 2.0]], 1e-3)
    >>> L = loop_controller(K, label="a 2DOF controller")
    >>> L.K_discrete.ninputs, round(float(control.dcgain(L.K_discrete)), 6), L.K_two_dof.ninputs
    (1, 1.25, 2)
    """
    Kss = control.ss(K)
    tb = timebase_of(Kss)
    if not isinstance(tb, Discrete):
        raise DataError(f"the controller in the loop ({label}) must be discrete-time, got {tb}")
    if Kss.noutputs != 1 or Kss.ninputs not in (1, 2):
        raise ShapeError(f"the controller in the loop ({label}) must be 1x1 (e_y -> u) or 1x2 "
                         f"([r_z; e_y] -> u), got {Kss.noutputs}x{Kss.ninputs}")
    Kl = Kss if Kss.ninputs == 1 else control.ss(Kss.A, Kss.B[:, [1]], Kss.C, Kss.D[:, [1]],
                                                 tb.ts_s)
    if not all(np.all(np.isfinite(np.asarray(m, dtype=float))) for m in (Kl.A, Kl.B, Kl.C, Kl.D)):
        raise DataError(f"the controller in the loop ({label}) has non-finite matrices")
    if Kl.nstates and np.min(np.abs(np.linalg.eigvals(np.asarray(Kl.A)) + 1.0)) < 1e-9:
        raise DataError(f"the controller in the loop ({label}) has a pole at z = -1: no "
                        "continuous equivalent to grade it on the FEM model")
    return LoopController(Kl, d2c(Kl), float(tb.ts_s), str(label), excitation_gain,
                          Kss if Kss.ninputs == 2 else None)
