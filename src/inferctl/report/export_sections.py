"""Parallel modal sections of a discrete controller, checked against its state space.

Why not direct-form biquads.  The controllers of Ch. 5 and 7 have poles clustered near ``z =
1`` (1 kHz rate, modes from about 5 Hz up, an integrator) and, for ``K9_NP`` and ``K9_RP``,
unstable poles.  The roots of a direct-form denominator ``1 + a1 z^-1 + a2 z^-2`` move by
``|d lambda| ~ eps / |lambda - lambda*|`` when ``a1, a2`` are rounded: a resonance at 5 Hz
(``|lambda - lambda*| = 0.06``) loses a factor 30 in its pole position, and a cascade per
input of a two-input unstable controller copies the unstable poles outside the loop (the
float error of that cascade was 561 on ``K9_NP``).  Jackson, *Digital Filters and Signal
Processing* (3rd ed., 1996), Sec. 11.5-11.6, shows that a parallel realization of first- and
second-order sections in the normal ("coupled", Gold & Rader, *Digital Processing of Signals*,
1969) form ``[[sigma, omega], [-omega, sigma]]`` has a pole sensitivity independent of the
pole's distance to the real axis, and that the rounding noise of each section is shaped by
that section alone.  Middleton & Goodwin, *Digital Control and Estimation: A Unified
Approach* (1990), Ch. 3-4, show that near ``z = 1`` the increment form (the delta operator,
``x[k+1] = x[k] + ts (delta x)[k]``) keeps the relative accuracy of ``1 - lambda``, which a
stored ``lambda`` loses (a float ``sigma = 0.998`` carries ``1 - sigma`` to 3e-5 relative, a
float ``sigma - 1`` to 6e-8).

The structure.  :func:`inferctl.lti.modal.modal_realization` brings ``K`` to block-diagonal
form (exact power-of-two balancing, real Schur form, Sylvester decoupling with a bounded
condition number per split, normal form of each complex pair; close eigenvalues stay in one
block).  Each block ``i`` is one section with its own rows ``B_i`` of ``B`` and columns
``C_i`` of ``C`` (a multi-input controller needs no per-input cascade: every mode appears
once); ``D`` is added once::

    u_c[k]   = D e[k] + sum_i C_i x_i[k]
    x_i[k+1] = x_i[k] + (F_i x_i[k] + B_i e[k]),  F_i = A_i - I   (increment form)
    x_i[k+1] =           F_i x_i[k] + B_i e[k],   F_i = A_i       (shift form)

A section is in increment form when the real parts of all its poles exceed 1/2 (then ``|sigma
- 1| < |sigma|``: ``sigma - 1`` sits on a finer float grid than ``sigma``; the integrator, the
low resonances, the unstable pairs near ``z = 1``), in shift form otherwise (fast poles, where
the increment form would round a larger number and round once more per step).  Measured in C
on the default run's controllers (``tests/report/test_export_target.py``): all-shift sections
had up to 9x the float error of this rule (``K9_NP`` of the FEM model, open loop; 4-5x on
``K4_NP`` and ``K4_RP``), all-increment sections up to 1.35x (``K4_RP``).  ``F_i`` is
``sigma`` (real pole), ``[[sigma, omega], [-omega, sigma]]`` (complex pair, normal form) or the
decoupled Schur block (a cluster of close poles), minus ``I`` in increment form.  The
sections' frequency response is checked against the state space on a log grid up to Nyquist,
with the coefficients in double and rounded to float; the errors are stored in the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.lti.modal import modal_realization
from inferctl.lti.realization import balance_states
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["ControllerSections", "ModalSection", "SectionOptions", "controller_sections",
           "sections_frequency_response"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SectionOptions:
    """Options of :func:`controller_sections`.

    Attributes
    ----------
    cond_max : float
        Bound on the condition number of each decoupling step
        (:func:`~inferctl.lti.modal.block_diagonal_schur`).
    n_check : int
        Points of the log grid (1e-3 Hz .. 0.999 Nyquist) of the check.
    max_rel_error : float
        Largest allowed relative difference of the (double) sections to the state space.
    increment_min_real : float
        A section whose poles all have a real part above this is written in increment form
        (``F_i = A_i - I``), the others in shift form (``F_i = A_i``).
    """

    cond_max: float = 1e8
    n_check: int = 400
    max_rel_error: float = 1e-6
    increment_min_real: float = 0.5


@dataclass(frozen=True, eq=False)
class ModalSection:
    """One parallel section, contribution ``C x_i[k]`` to ``u_c[k]``.

    Increment form: ``x_i[k+1] = x_i[k] + (F x_i[k] + B e[k])``; shift form: ``x_i[k+1] = F
    x_i[k] + B e[k]``.

    Attributes
    ----------
    kind : str
        ``"real"``, ``"complex"`` (normal form) or ``"cluster"``.
    increment : bool
        Increment form (``F = A_i - I``) or shift form (``F = A_i``).
    F : ndarray, shape (q, q)
        ``A_i - I`` or ``A_i``.
    B : ndarray, shape (q, m)
        Input rows (inputs in the controller's order).
    C : ndarray, shape (1, q)
        Output columns.
    poles_z : ndarray of complex
        The section's poles (z-plane).
    """

    kind: str
    increment: bool
    F: Array
    B: Array
    C: Array
    poles_z: NDArray[np.complex128]

    @property
    def A(self) -> Array:
        """The section's state matrix ``A_i``."""
        return self.F + np.eye(self.F.shape[0]) if self.increment else self.F


@dataclass(frozen=True, eq=False)
class ControllerSections:
    """A one-output discrete controller as parallel sections plus the feedthrough ``D``.

    Attributes
    ----------
    input_names : tuple of str
        The inputs ``e`` in order.
    ts_s : float
        Sampling time (s).
    D : ndarray, shape (1, m)
        Feedthrough, added once.
    sections : tuple of ModalSection
        The sections, ordered by pole frequency.
    transform_cond : float
        Condition number of the modal transformation (exact diagonal scalings excluded).
    max_rel_error : float
        Largest relative difference of the sections' response to the state space (double).
    max_rel_error_float : float
        The same with every coefficient rounded to single precision.
    ss_max_rel_error_float : float
        The state space's response with its coefficients rounded to single precision, against
        itself in double (the same grid and measure, for comparison).
    """

    input_names: tuple[str, ...]
    ts_s: float
    D: Array
    sections: tuple[ModalSection, ...]
    transform_cond: float
    max_rel_error: float
    max_rel_error_float: float
    ss_max_rel_error_float: float

    @property
    def n_states(self) -> int:
        """Total number of section states."""
        return sum(s.F.shape[0] for s in self.sections)


def sections_frequency_response(sections: tuple[ModalSection, ...], D: Array,
                                omega_rad_s: NDArray[np.float64], ts_s: float) -> NDArray[np.complex128]:
    """Frequency response ``D + sum_i C_i (z I - A_i)^-1 B_i`` at ``z = exp(j omega ts)``.

    Parameters
    ----------
    sections : tuple of ModalSection
        The sections.
    D : ndarray, shape (1, m)
        Feedthrough.
    omega_rad_s : ndarray
        Frequencies (rad/s).
    ts_s : float
        Sampling time (s).

    Returns
    -------
    ndarray, shape (n_freq, 1, m)
        The response (layout of :class:`~inferctl.lti.frd.FrequencyResponse`).
    """
    z = np.exp(1j * np.asarray(omega_rad_s, dtype=float) * ts_s)
    h = np.repeat(np.asarray(D, dtype=complex)[None], z.size, axis=0)
    for s in sections:
        q = s.F.shape[0]
        shift = 1.0 if s.increment else 0.0  # zI - A_i = (z - 1) I - F_i in increment form
        M = (z - shift)[:, None, None] * np.eye(q)[None] - s.F[None]
        h += s.C[None] @ np.linalg.solve(M, np.broadcast_to(s.B, (z.size, *s.B.shape)))
    return h


def _rel_error(h: NDArray[np.complex128], h_ref: NDArray[np.complex128]) -> float:
    """Largest ``|h - h_ref| / |h_ref|`` per channel, the magnitude floored at 1e-6 of its peak."""
    err = 0.0
    for j in range(h_ref.shape[2]):
        mag = np.abs(h_ref[:, 0, j])
        floor = max(float(np.max(mag)) * 1e-6, 1e-300)
        err = max(err, float(np.max(np.abs(h[:, 0, j] - h_ref[:, 0, j]) / np.maximum(mag, floor))))
    return err


def _ss_response(A: Array, B: Array, C: Array, D: Array, omega_rad_s: NDArray[np.float64],
                 ts_s: float) -> NDArray[np.complex128]:
    """``C (zI - A)^-1 B + D`` by one LU solve per point on the balanced state space."""
    t = balance_states(A, B, C) if A.size else np.ones(0)
    Ab, Bb, Cb = A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :]
    eye = np.eye(A.shape[0])
    z = np.exp(1j * omega_rad_s * ts_s)
    out = np.empty((z.size, *D.shape), dtype=complex)
    for k0 in range(0, z.size, 50):  # batches of 50 points bound the memory
        zk = z[k0:k0 + 50]
        M = zk[:, None, None] * eye[None] - Ab[None]
        out[k0:k0 + 50] = Cb[None] @ np.linalg.solve(M, np.broadcast_to(Bb, (zk.size, *Bb.shape))) + D
    return out


def _use_increment(poles_z: NDArray[np.complex128], opt: SectionOptions) -> bool:
    """Increment form for a section whose poles all have real parts above ``increment_min_real``."""
    return bool(np.min(poles_z.real) > opt.increment_min_real)


def _as_float32(sections: tuple[ModalSection, ...]) -> tuple[ModalSection, ...]:
    def r(M: Array) -> Array:
        return np.asarray(np.asarray(M, dtype=np.float32), dtype=float)
    return tuple(ModalSection(s.kind, s.increment, r(s.F), r(s.B), r(s.C), s.poles_z)
                 for s in sections)


def controller_sections(K: control.StateSpace, input_names: tuple[str, ...], *,
                        options: SectionOptions | None = None) -> ControllerSections:
    """Parallel modal sections of a one-output discrete controller, checked against ``K``.

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller, one output, ``len(input_names)`` inputs.
    input_names : tuple of str
        The names of its inputs.
    options : SectionOptions, optional
        Decoupling bound and check.

    Returns
    -------
    ControllerSections
        The sections, ``D`` and the check's errors.

    Raises
    ------
    DataError
        For a continuous controller, a shape other than ``1 x len(input_names)``, or sections
        whose response differs from the state space by more than ``options.max_rel_error``.
    """
    opt = options or SectionOptions()
    tb = timebase_of(K)
    if not isinstance(tb, Discrete):
        raise DataError("controller_sections needs a discrete controller; discretize it first")
    if K.noutputs != 1 or K.ninputs != len(input_names):
        raise DataError(f"controller_sections needs one output and {len(input_names)} input(s), "
                        f"got {K.noutputs} x {K.ninputs}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    mr = modal_realization(A, B.reshape(K.nstates, K.ninputs), C.reshape(1, K.nstates),
                           D.reshape(1, K.ninputs), cond_max=opt.cond_max)
    secs = []
    for b in mr.blocks:
        sl = slice(b.start, b.start + b.size)
        inc = _use_increment(b.eigenvalues, opt)
        F = mr.A[sl, sl] - np.eye(b.size) if inc else mr.A[sl, sl].copy()
        secs.append(ModalSection(b.kind, inc, F, mr.B[sl].copy(), mr.C[:, sl].copy(), b.eigenvalues))
    om = 2 * np.pi * np.logspace(-3, np.log10(0.999 / (2 * tb.ts_s)), opt.n_check)
    h_ss = _ss_response(A, B.reshape(K.nstates, K.ninputs), C.reshape(1, K.nstates),
                        D.reshape(1, K.ninputs), om, tb.ts_s)
    err = _rel_error(sections_frequency_response(tuple(secs), mr.D, om, tb.ts_s), h_ss)
    if not err <= opt.max_rel_error:
        raise DataError(f"the parallel sections differ from the state space by {err:.3g} "
                        f"(relative, > {opt.max_rel_error:g}) on a log grid up to Nyquist; the "
                        f"modal transformation is too ill-conditioned (cond {mr.cond:.3g}): "
                        "lower SectionOptions.cond_max to keep more poles in one block")
    d32 = np.asarray(np.asarray(mr.D, dtype=np.float32), dtype=float)
    err32 = _rel_error(sections_frequency_response(_as_float32(tuple(secs)), d32, om, tb.ts_s), h_ss)
    A32, B32, C32, D32 = (np.asarray(np.asarray(M, dtype=np.float32), dtype=float)
                          for M in (A, B.reshape(K.nstates, K.ninputs), C.reshape(1, K.nstates),
                                    D.reshape(1, K.ninputs)))
    ss32 = _rel_error(_ss_response(A32, B32, C32, D32, om, tb.ts_s), h_ss)
    return ControllerSections(tuple(input_names), tb.ts_s, mr.D, tuple(secs), mr.cond, err, err32,
                              ss32)
