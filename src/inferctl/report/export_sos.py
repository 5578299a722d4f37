"""Second-order sections of a discrete controller, checked against its state space.

A 13th-order (or higher) controller in direct state-space form loses digits in single
precision: its poles cluster near ``z = 1`` at a 1 kHz rate, and the rounding of the state
update is amplified by the conditioning of the realization.  A cascade of second-order
sections (poles and zeros paired, :func:`scipy.signal.zpk2sos`) keeps each section's
sensitivity small.  Each input channel ``u_c = sum_j K_j w_j`` of a multi-input controller
gets its own cascade; the sections' frequency response is checked against the state space.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.lti.realization import minimal_realization
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["ChannelSOS", "controller_sos", "sos_frequency_response"]


@dataclass(frozen=True, eq=False)
class ChannelSOS:
    """One input channel of a controller as second-order sections.

    Attributes
    ----------
    input_name : str
        The input signal of this channel (``r_z`` or ``e_y``).
    sos : ndarray, shape (n_sections, 6)
        Rows ``[b0, b1, b2, 1, a1, a2]`` (scipy's convention), gain included in the first.
    max_rel_error : float
        Largest ``|H_sos - H_ss| / max|H_ss|`` on a log grid up to Nyquist (the check).
    """

    input_name: str
    sos: NDArray[np.float64]
    max_rel_error: float


def sos_frequency_response(sos: NDArray[np.float64], omega_rad_s: NDArray[np.float64],
                           ts_s: float) -> NDArray[np.complex128]:
    """Frequency response of a cascade of sections at ``omega_rad_s`` (rad/s).

    Parameters
    ----------
    sos : ndarray, shape (n, 6)
        The sections.
    omega_rad_s : ndarray
        Frequencies (rad/s).
    ts_s : float
        Sampling time (s).

    Returns
    -------
    ndarray
        The response.
    """
    _, h = scipy.signal.sosfreqz(sos, worN=np.asarray(omega_rad_s) * ts_s)
    return np.asarray(h, dtype=complex)


def _zeros_poles_gain(A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64],
                      D: NDArray[np.float64]) -> tuple[NDArray, NDArray, float]:
    """Return invariant zeros (Rosenbrock pencil), poles and gain of a discrete SISO state space.

    No transfer-function polynomial is formed (it loses digits at high order).
    """
    n = A.shape[0]
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    gz = scipy.linalg.eigvals(M, N)
    zeros = gz[np.isfinite(gz) & (np.abs(gz) < 1e8)]
    poles = np.linalg.eigvals(A)
    # gain: least-squares match of the frequency response on a few points of the unit circle
    zz = np.exp(1j * np.linspace(0.05, 3.0, 16))
    h = np.array([(C @ np.linalg.solve(zk * np.eye(n) - A, B) + D)[0, 0] for zk in zz])
    shape = np.array([np.prod(zk - zeros) / np.prod(zk - poles) for zk in zz])
    k = complex(np.vdot(shape, h) / np.vdot(shape, shape))
    return zeros, poles, float(k.real)


def _channel_sos(K: control.StateSpace, j: int) -> NDArray[np.float64]:
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    ts = timebase_of(K).ts_s  # type: ignore[union-attr]
    # our balanced minimal realization (python-control's minreal needs slycot, GPL, at run time)
    sub = minimal_realization(control.ss(A, B[:, [j]], C, D[:, [j]], ts))
    if sub.nstates == 0:
        return np.array([[float(np.asarray(sub.D)[0, 0]), 0.0, 0.0, 1.0, 0.0, 0.0]])
    z, p, k = _zeros_poles_gain(np.asarray(sub.A, dtype=float), np.asarray(sub.B, dtype=float),
                                np.asarray(sub.C, dtype=float), np.asarray(sub.D, dtype=float))
    sos = np.asarray(scipy.signal.zpk2sos(z, p, k, pairing="nearest"), dtype=float)
    # zpk2sos pads missing zeros at the origin, i.e. returns H(z) z^(n-m); put the delay back
    delay = p.size - z.size
    for row in sos[::-1]:
        while delay > 0 and row[2] == 0.0:
            row[:3] = [0.0, row[0], row[1]]
            delay -= 1
    if delay:
        raise DataError("cannot place the controller's delay in its second-order sections")
    return sos


def controller_sos(K: control.StateSpace, input_names: tuple[str, ...], *,
                   n_check: int = 400, max_rel_error: float = 1e-6) -> tuple[ChannelSOS, ...]:
    """Second-order sections of each input channel of a one-output discrete controller.

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller, one output.
    input_names : tuple of str
        The names of its inputs.
    n_check : int
        Points of the log grid (1e-4 .. 0.999 Nyquist) of the check.
    max_rel_error : float
        Largest allowed relative difference to the state space on that grid.

    Returns
    -------
    tuple of ChannelSOS
        One cascade per input.

    Raises
    ------
    DataError
        For a continuous controller, more than one output, or sections whose response
        differs from the state space by more than ``max_rel_error``.
    """
    tb = timebase_of(K)
    if not isinstance(tb, Discrete):
        raise DataError("controller_sos needs a discrete controller; discretize it first")
    if K.noutputs != 1 or K.ninputs != len(input_names):
        raise DataError(f"controller_sos needs one output and {len(input_names)} input(s), got "
                        f"{K.noutputs} x {K.ninputs}")
    om = 2 * np.pi * np.logspace(-4, np.log10(0.999 / (2 * tb.ts_s)), n_check)
    out = []
    for j, name in enumerate(input_names):
        sos = _channel_sos(K, j)
        h_ss = np.asarray(control.frequency_response(K[0, j], om).complex).ravel()
        h_sos = sos_frequency_response(sos, om, tb.ts_s)
        err = float(np.max(np.abs(h_sos - h_ss)) / max(float(np.max(np.abs(h_ss))), 1e-300))
        if not err <= max_rel_error:
            raise DataError(f"second-order sections of channel {name} differ from the state "
                            f"space by {err:.3g} (relative); export the state-space form only")
        out.append(ChannelSOS(name, sos, err))
    return tuple(out)

