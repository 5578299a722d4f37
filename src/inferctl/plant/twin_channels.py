"""The digital twin seen through a :class:`~inferctl.plant.channels.Channels` selection (issue 20).

:class:`ChannelTwin` gives, for ``m`` inputs, ``p`` measured outputs and ``q`` performance
variables, what :class:`~inferctl.plant.twin.DigitalTwin` gives for the thesis's loop: the exact
FRF ``u -> [z; y]`` (ZOH, delay, mismatch, aliased modes, linearized bracket), the exact linear
model, the linear closed loop with a controller and a closed-loop run with noise,
quantization and the bracket's nonlinearity.  The controller has ``m`` outputs and reads
``[r_z; e_y]`` (``q + p`` inputs, the inferential ``K = [K1 K2]`` of eq. (3.13)) or ``e_y``
alone (``p`` inputs, feedback ``u_c = K e_y``), ``e_y = r_y - y``, and ``u = u_c + r_u``.

For the ``"siso"`` preset the FRF and the linear model are the twin's own arrays, bit for bit
(the columns and rows are formed with the same floating-point operations as
``DigitalTwin._u_columns`` and ``DigitalTwin._zy_rows``); the closed-loop run uses its own
kernel (:mod:`inferctl.plant._kernel_mimo`) and agrees with the SISO run to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array, as_positive_float
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.plant import _kernel_mimo
from inferctl.plant.channels import Channels, Combination, PointMotion
from inferctl.plant.twin import DigitalTwin

__all__ = ["ChannelRecord", "ChannelTwin"]


def _combine(stack: NDArray[np.float64], weights: tuple[float, float, float]) -> NDArray[np.float64]:
    """``sum_k weights[k] * stack[k]`` over the nonzero weights, ascending ``k``.

    Equal nonzero weights ``w`` are applied once after the sum, ``w * (s_a + s_b)``: for the
    thesis's ``u = a1 = a3`` and ``y = (s1 + s3)/2`` this is exactly the twin's arithmetic.
    """
    nz = [k for k, w in enumerate(weights) if w != 0.0]
    ws = {weights[k] for k in nz}
    if len(ws) == 1:
        acc = stack[nz[0]]
        for k in nz[1:]:
            acc = acc + stack[k]
        w = ws.pop()
        return np.array(acc if w == 1.0 else w * acc, dtype=float)
    acc = weights[nz[0]] * stack[nz[0]]
    for k in nz[1:]:
        acc = acc + weights[k] * stack[k]
    return np.asarray(acc, dtype=float)


@dataclass(frozen=True, eq=False)
class ChannelRecord:
    """Samples of one closed-loop run of a :class:`ChannelTwin`.

    Attributes
    ----------
    ts_s : float
        Sampling time in s.
    input_names, output_names, performance_names : tuple of str
        Names of the ``m`` inputs, ``p`` measured outputs, ``q`` performance variables.
    r_z, r_y, r_u : ndarray, shape (n, q), (n, p), (n, m)
        References and input excitation as applied (m, m, A).
    u : ndarray, shape (n, m)
        Plant input ``u = u_c + r_u`` in A.
    y : ndarray, shape (n, p)
        Measured outputs in m (noise and quantization of the sensors included).
    z : ndarray, shape (n, q)
        Performance variables: sensor combinations as measured, point motions noise-free.
    sensors : ndarray, shape (n, 3)
        Measured s1, s2, s3 in m.
    seed : int
        Seed of the noise generator.
    """

    ts_s: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    performance_names: tuple[str, ...]
    r_z: NDArray[np.float64]
    r_y: NDArray[np.float64]
    r_u: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]
    sensors: NDArray[np.float64]
    seed: int

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.u.shape[0])


@dataclass(frozen=True, eq=False)
class ChannelTwin:
    """The twin with ``m`` inputs, ``p`` measured outputs, ``q`` performance variables.

    Parameters
    ----------
    twin : DigitalTwin
        The twin.
    channels : Channels
        The selection (:meth:`Channels.preset <inferctl.plant.channels.Channels.preset>`).

    Examples
    --------
    >>> ct = ChannelTwin(DigitalTwin.build(), Channels.preset("a1_a3"))
    >>> ct.frf([2 * 3.141592653589793 * 20.0]).shape      # [z; s1; s3] from [a1, a3]
    (3, 2)
    """

    twin: DigitalTwin
    channels: Channels

    def __post_init__(self) -> None:
        if not isinstance(self.twin, DigitalTwin):
            raise DataError(f"twin must be a DigitalTwin, got {type(self.twin).__name__}")
        if not isinstance(self.channels, Channels):
            raise DataError(f"channels must be a Channels selection, got "
                            f"{type(self.channels).__name__}")
        self.output_rows()  # raises for a point outside the beam

    # ------------------------------------------------------------------ names
    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        return self.twin.ts_s

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs."""
        return self.channels.input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the measured outputs."""
        return self.channels.output_names

    @property
    def performance_names(self) -> tuple[str, ...]:
        """Names of the performance variables."""
        return self.channels.performance_names

    @property
    def truth(self) -> ChannelTwin:
        """The exact dynamics: this object (exact FRF, linear model, runs)."""
        return self

    # ------------------------------------------------------------------ transducer matrices
    def input_columns(self, *, substep: bool = False) -> NDArray[np.float64]:
        """Discretized input columns ``(n_modes, 2, m)`` of the inputs (one sample, or a sub-step)."""
        Bd = self.twin.Bd_sub if substep else self.twin.Bd
        stack = np.moveaxis(Bd[:, :, :3], 2, 0)  # (3, n_modes, 2)
        return np.stack([_combine(stack, c.weights) for c in self.channels.inputs], axis=2)

    def output_rows(self) -> NDArray[np.float64]:
        """Rows ``(q + p, n_modes)`` of ``[z; y]`` on the modal displacements ``q_r``."""
        fem, phi = self.twin.modal.fem, self.twin.modal.phi
        rows = []
        for c in (*self.channels.performance, *self.channels.outputs):
            if isinstance(c, Combination):
                rows.append(_combine(self.twin.c_sens, c.weights))
            else:
                row = fem.slope_row(c.x_m) if c.kind == "rotation" else fem.displacement_row(c.x_m)
                rows.append(np.asarray(row @ phi, dtype=float))
        return np.vstack(rows)

    # ------------------------------------------------------------------ linear responses
    def frf(self, omega_rad_s: ArrayLike) -> FrequencyResponse:
        """Exact linear FRF ``u -> [z; y]`` (as :meth:`DigitalTwin.frf`, for the selection).

        Parameters
        ----------
        omega_rad_s : array_like, shape (n_freq,)
            Frequencies in rad/s in ``[0, pi/ts_s]``.

        Returns
        -------
        FrequencyResponse
            Shape ``(n_freq, q + p, m)``, outputs performance then measured names, inputs the
            input names, in m/A (rad/A for a rotation), time base ``Discrete(ts_s)``.
        """
        data = self.twin._modal_frf(omega_rad_s, self.input_columns(), self.output_rows())
        ch = self.channels
        return FrequencyResponse(as_array(omega_rad_s, "omega_rad_s", ndim=1), data,
                                 (*ch.performance_names, *ch.output_names), ch.input_names,
                                 self.twin.timebase)

    def linear_model(self, *, f_max_hz: float | None = None) -> control.StateSpace:
        """Exact discrete linear model ``u -> [z; y]`` (as :meth:`DigitalTwin.linear_model`).

        States: the modal states, then ``delay_samples`` delay stages of ``m`` states each
        (stage ``j``, input ``i`` at index ``2 n_modes + j m + i``; stage 0 the newest).

        Parameters
        ----------
        f_max_hz : float, optional
            Keep only modes at or below this frequency in Hz (no longer exact).

        Returns
        -------
        control.StateSpace
            ``dt = ts_s``, inputs the input names, outputs performance then measured names.
        """
        tw = self.twin
        keep = np.ones(tw.modal.n_modes, dtype=bool)
        if f_max_hz is not None:
            keep = tw.modal.freqs_hz <= as_positive_float(f_max_hz, "f_max_hz")
        idx = np.flatnonzero(keep)
        nm, m = idx.size, self.channels.n_inputs
        nd = int(tw.params.delay_samples)
        n = 2 * nm + nd * m
        A = np.zeros((n, n))
        for j, r in enumerate(idx):
            A[2 * j: 2 * j + 2, 2 * j: 2 * j + 2] = tw.Ad[r]
        bu = self.input_columns()[idx].reshape(2 * nm, m)
        B = np.zeros((n, m))
        if nd:
            A[: 2 * nm, 2 * nm + (nd - 1) * m: 2 * nm + nd * m] = bu
            for j in range(nd - 1, 0, -1):
                for i in range(m):
                    A[2 * nm + j * m + i, 2 * nm + (j - 1) * m + i] = 1.0
            B[2 * nm: 2 * nm + m, :] = np.eye(m)
        else:
            B[: 2 * nm, :] = bu
        rows = self.output_rows()
        C = np.zeros((rows.shape[0], n))
        C[:, 0: 2 * nm: 2] = rows[:, idx]
        ch = self.channels
        return control.ss(A, B, C, np.zeros((rows.shape[0], m)), tw.ts_s,
                          inputs=list(ch.input_names),
                          outputs=[*ch.performance_names, *ch.output_names])

    def controller_matrices(self, controller: object) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Check a controller and return ``(A, B, C, D)`` with inputs ``[r_z (q); e_y (p)]``.

        A controller with ``p`` inputs is pure feedback on ``e_y``: its ``r_z`` columns are zero
        (``K1 = 0``; the SISO twin's one-input convention ``K1 = K2`` is given here as ``[K K]``).

        Parameters
        ----------
        controller : control.StateSpace or control.TransferFunction
            Discrete, ``dt == ts_s``, ``m`` outputs, ``p`` or ``q + p`` inputs.

        Returns
        -------
        tuple of ndarray
            ``A (n_c, n_c)``, ``B (n_c, q + p)``, ``C (m, n_c)``, ``D (m, q + p)``.

        Raises
        ------
        DataError
            Not a python-control system, continuous time, other sampling time, NaN/inf.
        ShapeError
            Wrong number of outputs or inputs.
        """
        if isinstance(controller, control.TransferFunction):
            controller = control.ss(controller)
        if not isinstance(controller, control.StateSpace):
            raise DataError(f"controller must be a python-control StateSpace, got "
                            f"{type(controller).__name__}")
        tb = timebase_of(controller)
        if not isinstance(tb, Discrete) or not math.isclose(tb.ts_s, self.ts_s, rel_tol=1e-9):
            raise DataError(f"controller must be discrete-time at the twin's ts_s = {self.ts_s} s "
                            f"(got {tb}); discretize it first (control.c2d(K, ts_s, 'tustin'))")
        A, B, C, D = (np.asarray(x, dtype=float) for x in (controller.A, controller.B,
                                                            controller.C, controller.D))
        m, p, q = self.channels.n_inputs, self.channels.n_outputs, self.channels.n_performance
        if C.shape[0] != m:
            raise ShapeError(f"controller must have m = {m} outputs (one per input "
                             f"{list(self.input_names)}), got {C.shape[0]}")
        if B.shape[1] == p:
            B = np.hstack([np.zeros((B.shape[0], q)), B])
            D = np.hstack([np.zeros((m, q)), D])
        elif B.shape[1] != q + p:
            raise ShapeError(f"controller must have p = {p} inputs e_y or q + p = {q + p} inputs "
                             f"[r_z; e_y], got {B.shape[1]}")
        for nm_, x in (("A", A), ("B", B), ("C", C), ("D", D)):
            if not np.all(np.isfinite(x)):
                raise DataError(f"controller matrix {nm_} contains NaN or inf")
        nc = A.shape[0] if A.size else 0
        return (A.reshape(nc, nc), B.reshape(nc, q + p), C.reshape(m, nc), D.reshape(m, q + p))

    def linear_closed_loop(self, controller: control.StateSpace) -> control.StateSpace:
        """Linear closed loop ``[r_z; r_y; r_u] -> [z; y; u]`` of :meth:`linear_model` and ``controller``.

        Parameters
        ----------
        controller : control.StateSpace
            See :meth:`controller_matrices`.

        Returns
        -------
        control.StateSpace
            Inputs ``r_z`` (q), ``r_y`` (p), ``r_u`` (m); outputs ``z`` (q), ``y`` (p), ``u`` (m).
        """
        Ac, Bc, Cc, Dc = self.controller_matrices(controller)
        G = self.linear_model()
        A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
        m, p, q = self.channels.n_inputs, self.channels.n_outputs, self.channels.n_performance
        Cz, Cy = C[:q], C[q:]
        Bc1, Bc2, Dc1, Dc2 = Bc[:, :q], Bc[:, q:], Dc[:, :q], Dc[:, q:]
        nc = Ac.shape[0]
        Acl = np.block([[A - B @ Dc2 @ Cy, B @ Cc], [-Bc2 @ Cy, Ac]])
        Bcl = np.block([[B @ Dc1, B @ Dc2, B], [Bc1, Bc2, np.zeros((nc, m))]])
        Ccl = np.block([[Cz, np.zeros((q, nc))], [Cy, np.zeros((p, nc))], [-Dc2 @ Cy, Cc]])
        Dcl = np.block([[np.zeros((q + p, q + p + m))], [Dc1, Dc2, np.eye(m)]])
        ch = self.channels
        ins = [f"r_{n}" for n in (*ch.performance_names, *ch.output_names, *ch.input_names)]
        return control.ss(Acl, Bcl, Ccl, Dcl, self.ts_s, inputs=ins,
                          outputs=[*ch.performance_names, *ch.output_names, *ch.input_names])

    # ------------------------------------------------------------------ simulation
    def _signal(self, v: ArrayLike | None, name: str, n: int | None, width: int) -> NDArray | None:
        if v is None:
            return None
        a = as_array(v, name)
        if a.ndim == 1 and width == 1:
            a = a[:, None]
        if a.ndim != 2 or a.shape[1] != width or (n is not None and a.shape[0] != n):
            raise ShapeError(f"{name} must have shape (n_samples, {width}) (one column per "
                             f"channel), got {a.shape}")
        return np.ascontiguousarray(a, dtype=float)

    def run_closed_loop(self, controller: control.StateSpace, r_z: ArrayLike | None = None,
                        r_y: ArrayLike | None = None, r_u: ArrayLike | None = None, *,
                        seed: int, use_numba: bool = True) -> ChannelRecord:
        """Run a closed-loop experiment on the twin with the selected channels.

        Parameters
        ----------
        controller : control.StateSpace
            Discrete, ``m`` outputs, ``p`` inputs ``e_y`` or ``q + p`` inputs ``[r_z; e_y]``.
        r_z, r_y, r_u : array_like, shape (n, q), (n, p), (n, m), optional
            References (m) and input excitation (A); ``None`` means zeros, at least one given.
        seed : int
            Seed of the sensor noise (the same noise as :meth:`DigitalTwin.run_closed_loop`).
        use_numba : bool
            Compiled kernel (default) or the pure-Python loop.

        Returns
        -------
        ChannelRecord
            The record, one column per channel.

        Raises
        ------
        DataError, ShapeError
            Bad controller (see :meth:`controller_matrices`), no reference, wrong shapes, NaN.
        """
        Ac, Bc, Cc, Dc = self.controller_matrices(controller)
        ch = self.channels
        m, p, q = ch.n_inputs, ch.n_outputs, ch.n_performance
        given = [(k, v, w) for k, v, w in (("r_z", r_z, q), ("r_y", r_y, p), ("r_u", r_u, m))
                 if v is not None]
        if not given:
            raise DataError("give at least one of r_z, r_y, r_u (it fixes the number of samples)")
        n0 = self._signal(given[0][1], given[0][0], None, given[0][2])
        n = int(n0.shape[0]) if n0 is not None else 0
        sig = {}
        for k, v, w in (("r_z", r_z, q), ("r_y", r_y, p), ("r_u", r_u, m)):
            a = self._signal(v, k, n, w)
            sig[k] = np.zeros((n, w)) if a is None else a
        tw = self.twin
        prm = tw.params
        noise = tw._noise(n, int(seed))
        nl = prm.bracket_k3_n_m3 != 0 and prm.bracket_mass_kg > 0
        n_sub = int(prm.n_substeps) if nl else 0
        n_nl = int(np.sum(tw.modal.freqs_hz <= prm.nl_modes_max_hz))
        pts = [i for i, c in enumerate(ch.performance) if isinstance(c, PointMotion)]
        rows = self.output_rows()
        Cp = np.ascontiguousarray(rows[pts]) if pts else np.zeros((0, tw.modal.n_modes))
        u = np.zeros((n, m))
        y = np.zeros((n, p))
        sens = np.zeros((n, 3))
        sens_free = np.zeros((n, 3))
        pt = np.zeros((n, len(pts)))
        loop = _kernel_mimo.loop_mimo_nb if use_numba else _kernel_mimo.loop_mimo_py
        loop(np.zeros((tw.modal.n_modes, 2)), np.zeros(Ac.shape[0]),
             np.zeros((int(prm.delay_samples), m)), 0, n, tw.Ad,
             np.ascontiguousarray(self.input_columns()), np.ascontiguousarray(tw.c_sens),
             np.ascontiguousarray(ch.output_matrix), Cp, np.ascontiguousarray(Ac),
             np.ascontiguousarray(Bc), np.ascontiguousarray(Cc), np.ascontiguousarray(Dc),
             sig["r_z"], sig["r_y"], sig["r_u"], noise, float(prm.quantization_m), n_sub, n_nl,
             tw.Ad_sub, np.ascontiguousarray(self.input_columns(substep=True)),
             np.ascontiguousarray(tw.Bd_sub[:, :, 3]), np.ascontiguousarray(tw.c_nl),
             float(prm.bracket_k3_n_m3), tw.bracket_k_n_m * float(prm.bracket_k3_cap),
             u, y, sens, sens_free, pt, np.zeros(q + p), np.zeros(Ac.shape[0]), np.zeros(m))
        z = np.zeros((n, q))
        for i, c in enumerate(ch.performance):
            if isinstance(c, PointMotion):
                z[:, i] = pt[:, pts.index(i)]
            else:
                z[:, i] = sens @ np.asarray(c.weights)
        return ChannelRecord(self.ts_s, ch.input_names, ch.output_names, ch.performance_names,
                             sig["r_z"], sig["r_y"], sig["r_u"], u, y, z, sens, int(seed))
