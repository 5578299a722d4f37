"""Which modes each actuator can reach: modal participation from the twin's FEM shapes (issue 20 item 6).

With mass-normalized modes ``W_r(x)`` (thesis eq. 2.15-2.20 for the analytical shapes; here the
twin's FEM), actuator ``i`` at ``x_i`` with gain ``g_i`` (N/A) drives mode ``r`` by the modal force
``g_i W_r(x_i)`` per ampere, and sensor ``j`` sees it by ``W_r(x_j)``: the modal expansion
``G_ji = sum_r g_i W_r(x_i) W_r(x_j) h_r`` (docs/mimo.md, Maxwell-Betti). An actuator at a node of
mode ``r`` (``W_r(x_i) = 0``) cannot move it; the centre actuator ``a2`` sits at the node of every
antisymmetric (rotational) mode of a symmetric beam.

For an over-actuated configuration the extra input direction ``N`` (the null space of the
static ``Gy``, :func:`inferctl.design.mimo_weights.static_decoupling`) is a combination of the
actuators; its modal force ``sum_i N_i g_i W_r(x_i)`` is zero for the rigid-body (suspension)
modes at DC by construction, and :func:`modal_participation` reports it for every mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.design.mimo_weights import static_decoupling
from inferctl.errors import DataError
from inferctl.plant.twin import DigitalTwin

__all__ = ["ModalParticipation", "modal_participation", "participation_markdown"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ModalParticipation:
    """Modal forces of the actuators and modal amplitudes at the sensors.

    Attributes
    ----------
    freqs_hz : ndarray, shape (n,)
        Undamped mode frequencies (Hz).
    kinds : tuple of str
        ``"translation"`` (symmetric), ``"rotation"`` (antisymmetric) or ``"bracket"``.
    actuators : ndarray, shape (n, 3)
        ``g_i W_r(x_i)`` for ``a1, a2, a3`` (N/A per sqrt(kg)).
    sensors : ndarray, shape (n, 3)
        ``W_r(x_j)`` at ``s1, s2, s3`` (1/sqrt(kg)).
    null_direction : ndarray, shape (3,)
        The over-actuated configuration's extra input direction ``N`` (unit norm, A per A).
    null_force : ndarray, shape (n,)
        ``sum_i N_i g_i W_r(x_i)``: its modal force.
    """

    freqs_hz: Array
    kinds: tuple[str, ...]
    actuators: Array
    sensors: Array
    null_direction: Array
    null_force: Array

    def a2_relative(self) -> Array:
        """``|g_2 W_r(x_2)| / max(|g_1 W_r(x_1)|, |g_3 W_r(x_3)|)`` per mode.

        Returns
        -------
        ndarray, shape (n,)
        """
        outer = np.maximum(np.abs(self.actuators[:, 0]), np.abs(self.actuators[:, 2]))
        return np.asarray(np.abs(self.actuators[:, 1]) / outer)


def modal_participation(twin: DigitalTwin, *, f_max_hz: float = 1000.0) -> ModalParticipation:
    """Modal participation of ``a1, a2, a3`` and ``s1, s2, s3`` for the twin's modes below ``f_max_hz``.

    Parameters
    ----------
    twin : DigitalTwin
        The twin (its FEM mode shapes, positions and gains).
    f_max_hz : float
        Highest mode reported (Hz).

    Returns
    -------
    ModalParticipation

    Raises
    ------
    DataError
        If no mode lies below ``f_max_hz``.
    """
    p = twin.params
    f = twin.modes_hz()
    keep = f <= f_max_hz
    if not np.any(keep):
        raise DataError(f"no mode below f_max_hz = {f_max_hz} Hz")
    g = np.asarray(p.actuator_gains, dtype=float)
    Wa = twin.mode_shapes(np.asarray(p.actuator_positions_m, dtype=float))[keep]
    Ws = twin.mode_shapes(np.asarray(p.sensor_positions_m, dtype=float))[keep]
    act = Wa * g[None, :]
    ct = twin.with_channels("over_actuated")
    frf = ct.frf(2 * np.pi * np.array([1.0, 2.0, 3.0]))
    N = static_decoupling(frf, n_y=len(ct.output_names)).null_basis[:, 0]
    N = N / np.linalg.norm(N) * (1.0 if N[1] >= 0 else -1.0)
    kinds = tuple(k for k, ok in zip(twin.kinds, keep, strict=False) if ok)
    return ModalParticipation(f[keep], kinds, act, Ws, N, act @ N)


def participation_markdown(mp: ModalParticipation) -> str:
    """Markdown table of :class:`ModalParticipation` (docs/mimo.md, README).

    Parameters
    ----------
    mp : ModalParticipation

    Returns
    -------
    str
    """
    head = ("| mode (Hz) | kind | g W(x_a1) | g W(x_a2) | g W(x_a3) | a2 / outer | W(x_s2) (z) | "
            "null direction |")
    out = [head, "|---|---|---|---|---|---|---|---|"]
    rel = mp.a2_relative()
    for k in range(mp.freqs_hz.size):
        a = mp.actuators[k]
        out.append(f"| {mp.freqs_hz[k]:.1f} | {mp.kinds[k]} | {a[0]:.3f} | {a[1]:.3f} | "
                   f"{a[2]:.3f} | {rel[k]:.3f} | {mp.sensors[k, 1]:.3f} | {mp.null_force[k]:.3f} |")
    return "\n".join(out) + "\n"
