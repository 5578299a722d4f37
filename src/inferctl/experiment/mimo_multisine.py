"""Orthogonal random-phase multisines for ``m`` inputs over ``n_exp >= m`` experiments (issue 20).

Pintelon and Schoukens ("System Identification: A Frequency Domain Approach", 2nd ed. 2012,
Sec. 2.7 and 3.7; the orthogonal random-phase multisines of FdiTools): input ``i`` of
experiment ``e`` is a random-phase multisine ``U_i`` on the thesis's grid (Sec. 2.2.1,
eq. (2.1)-(2.5); :func:`~inferctl.experiment.multisine.design_multisine`) whose line spectrum
is multiplied by the entry ``T[i, e]`` of a matrix with ``T T^H = n_exp I`` and ``|T[i, e]| = 1``
(a DFT matrix, or a Hadamard matrix for ``m`` a power of two).  At every excited line the
reference matrix of the ``n_exp`` experiments is ``R(k) = diag(U(k)) T``, so
``R R^H = n_exp diag(|U_i(k)|^2)``: with equal amplitudes on the inputs it is a scaled unitary
matrix, the best conditioned ``R`` for the input power, which makes the covariance of
``G = Y R^+`` smallest (:mod:`inferctl.experiment.mimo_frf`).  Every channel of every
experiment keeps the rms of its multisine (``|T| = 1``), and each channel signal is itself a
:class:`~inferctl.experiment.multisine.Multisine` (amplitudes ``|T| A``, phases
``phi + arg T``), so grid, rms and crest factor follow the SISO conventions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.experiment.bla import random_phase_realizations
from inferctl.experiment.multisine import Multisine, PhaseMethod, design_multisine

__all__ = ["OrthogonalMultisine", "design_orthogonal_multisine", "orthogonal_matrix"]


def orthogonal_matrix(m: int, kind: str = "dft") -> NDArray[np.complex128]:
    """Return an ``m x m`` matrix with unit-modulus entries and ``T T^H = m I``.

    Parameters
    ----------
    m : int
        Number of inputs (and experiments), ``>= 1``.
    kind : {"dft", "hadamard"}
        ``T[i, e] = exp(-2 pi j i e / m)`` (any ``m``), or the Sylvester-Hadamard matrix of
        +-1 entries (``m`` a power of two).

    Returns
    -------
    ndarray, shape (m, m), complex
        The matrix.

    Raises
    ------
    DataError
        For ``m < 1``, an unknown kind, or a Hadamard matrix of a size that is not a power of two.

    Examples
    --------
    >>> orthogonal_matrix(2, "hadamard").real.tolist()
    [[1.0, 1.0], [1.0, -1.0]]
    """
    n = int(m)
    if n != m or n < 1:
        raise DataError(f"the number of inputs must be a positive integer, got {m!r}")
    if kind == "dft":
        k = np.arange(n)
        return np.asarray(np.exp(-2j * np.pi * np.outer(k, k) / n), dtype=complex)
    if kind == "hadamard":
        if n & (n - 1):
            raise DataError(f"a Hadamard matrix of size {n} needs a power of two; use kind='dft'")
        h = np.ones((1, 1))
        while h.shape[0] < n:
            h = np.block([[h, h], [h, -h]])
        return np.asarray(h, dtype=complex)
    raise DataError(f"kind must be 'dft' or 'hadamard', got {kind!r}")


@dataclass(frozen=True, eq=False)
class OrthogonalMultisine:
    """Multisines for ``m`` inputs over ``n_exp`` experiments, mixed by ``T``.

    Parameters
    ----------
    base : tuple of Multisine
        One multisine per input, all on the same lines (harmonics) and sampling time.
    matrix : array_like, shape (m, n_exp), complex
        ``T``: input ``i`` of experiment ``e`` has the spectrum ``T[i, e] U_i(k)``; rank ``m``.
    input_names : tuple of str
        Names of the inputs (the record's columns of ``r_u``, ``u``).

    Raises
    ------
    DataError
        Different lines or sampling times, a matrix of the wrong shape or of rank ``< m``,
        names of the wrong number.
    """

    base: tuple[Multisine, ...]
    matrix: NDArray[np.complex128]
    input_names: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.base:
            raise DataError("an orthogonal multisine needs at least one input multisine")
        b0 = self.base[0]
        for i, b in enumerate(self.base[1:], 1):
            if (b.period_samples != b0.period_samples or b.ts_s != b0.ts_s
                    or not np.array_equal(b.harmonics, b0.harmonics)):
                raise DataError(f"input {i}'s multisine has other lines or timing than input 0's; "
                                "all inputs must share the grid")
        t = np.array(self.matrix, dtype=complex)
        m = len(self.base)
        if t.ndim != 2 or t.shape[0] != m or t.shape[1] < m:
            raise DataError(f"matrix must have shape (m, n_exp) = ({m}, >= {m}), got {t.shape}")
        if not np.all(np.isfinite(t)) or np.linalg.matrix_rank(t) < m:
            raise DataError("matrix must be finite and of full row rank m (else the experiments "
                            "cannot separate the inputs)")
        if len(self.input_names) != m or len(set(self.input_names)) != m:
            raise DataError(f"give {m} distinct input names, got {self.input_names!r}")
        t.setflags(write=False)
        object.__setattr__(self, "matrix", t)
        object.__setattr__(self, "input_names", tuple(str(n) for n in self.input_names))

    @property
    def n_inputs(self) -> int:
        """Number ``m`` of inputs."""
        return len(self.base)

    @property
    def n_experiments(self) -> int:
        """Number ``n_exp`` of experiments."""
        return int(self.matrix.shape[1])

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        return self.base[0].ts_s

    @property
    def period_samples(self) -> int:
        """Samples per period."""
        return self.base[0].period_samples

    @property
    def harmonics(self) -> NDArray[np.int64]:
        """Excited harmonics of ``1/T`` (shared by all inputs)."""
        return self.base[0].harmonics

    @property
    def omega_rad_s(self) -> NDArray[np.float64]:
        """Excited frequencies in rad/s."""
        return self.base[0].omega_rad_s

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Excited frequencies in Hz."""
        return self.base[0].freqs_hz

    def channel(self, i: int, e: int) -> Multisine | None:
        """Input ``i``'s multisine in experiment ``e`` (``None`` if ``T[i, e] = 0``).

        Parameters
        ----------
        i, e : int
            Input and experiment.

        Returns
        -------
        Multisine or None
            Amplitudes ``|T[i, e]| A_i``, phases ``phi_i + arg T[i, e]``.
        """
        t = complex(self.matrix[i, e])
        if t == 0:
            return None
        b = self.base[i]
        return Multisine(b.ts_s, b.period_samples, b.harmonics, abs(t) * b.amplitudes,
                         b.phases + np.angle(t))

    def signals(self, e: int, n_periods: int) -> NDArray[np.float64]:
        """Return the excitation ``r_u`` of experiment ``e``, shape ``(n_periods * N, m)``.

        Parameters
        ----------
        e : int
            Experiment, ``0 <= e < n_exp``.
        n_periods : int
            Periods.

        Returns
        -------
        ndarray
            One column per input (A).
        """
        if not 0 <= int(e) < self.n_experiments:
            raise DataError(f"experiment index must be in [0, {self.n_experiments}), got {e!r}")
        cols = []
        for i in range(self.n_inputs):
            ms = self.channel(i, int(e))
            cols.append(np.zeros(self.period_samples * int(n_periods)) if ms is None
                        else ms.signal(n_periods))
        return np.column_stack(cols)

    def reference_spectra(self) -> NDArray[np.complex128]:
        """``R(k)`` of shape ``(F, m, n_exp)``: the DFT (eq. (2.4)) of one period, input by experiment."""
        u = np.stack([b.spectrum() for b in self.base], axis=1)  # (F, m)
        return np.asarray(u[:, :, None] * self.matrix[None, :, :], dtype=complex)

    def crest_factors(self) -> NDArray[np.float64]:
        """Crest factor of every channel and experiment, shape ``(m, n_exp)`` (0 for a zero channel)."""
        out = np.zeros((self.n_inputs, self.n_experiments))
        for i in range(self.n_inputs):
            for e in range(self.n_experiments):
                ms = self.channel(i, e)
                out[i, e] = 0.0 if ms is None else ms.crest_factor
        return out

    def realization(self, seed: int) -> OrthogonalMultisine:
        """Return the same lines, amplitudes and ``T`` with new random phases (for the BLA).

        Parameters
        ----------
        seed : int
            Seed of the new phases.

        Returns
        -------
        OrthogonalMultisine
            A new realization.
        """
        seeds = [int(s) for s in np.random.SeedSequence(int(seed)).generate_state(self.n_inputs)]
        new = tuple(random_phase_realizations(b, [s])[0] for b, s in zip(self.base, seeds,
                                                                          strict=True))
        return OrthogonalMultisine(new, self.matrix, self.input_names)


def design_orthogonal_multisine(
    input_names: Sequence[str],
    *,
    ts_s: float = 1e-3,
    period_s: float = 1.0,
    f_min_hz: float | None = None,
    f_max_hz: float | None = None,
    rms: float = 1.0,
    seed: int = 0,
    matrix: str | ArrayLike = "dft",
    phases: PhaseMethod = "random",
    harmonic_step: int = 1,
) -> OrthogonalMultisine:
    """Design orthogonal multisines for the named inputs (one experiment per input by default).

    Input 0 is :func:`~inferctl.experiment.multisine.design_multisine` with the given grid,
    rms and seed; the other inputs have the same lines and amplitudes and independent random
    phases (:func:`~inferctl.experiment.bla.random_phase_realizations`).

    Parameters
    ----------
    input_names : sequence of str
        The ``m`` inputs.
    ts_s, period_s, f_min_hz, f_max_hz, rms, phases, harmonic_step
        As :func:`~inferctl.experiment.multisine.design_multisine` (Hz, s, A rms per channel).
    seed : int
        Seed of the phases.
    matrix : {"dft", "hadamard"} or array_like
        ``T`` (:func:`orthogonal_matrix`), or any ``(m, n_exp)`` matrix of rank ``m`` (e.g. a
        non-orthogonal one, to compare).

    Returns
    -------
    OrthogonalMultisine
        The design.

    Raises
    ------
    DataError
        Bad grid (see ``design_multisine``), matrix or names.

    Examples
    --------
    >>> d = design_orthogonal_multisine(["a1", "a3"], period_s=0.1, f_min_hz=10, f_max_hz=400,
    ...                                 rms=0.5, matrix="hadamard")
    >>> d.n_experiments, d.signals(1, 2).shape, round(float(d.signals(1, 1)[:, 1].std()), 6)
    (2, (200, 2), 0.5)
    """
    names = tuple(str(n) for n in input_names)
    m = len(names)
    if m < 1:
        raise DataError("give at least one input name")
    b0 = design_multisine(ts_s=ts_s, period_s=period_s, f_min_hz=f_min_hz, f_max_hz=f_max_hz,
                          rms=rms, seed=seed, phases=phases, harmonic_step=harmonic_step)
    ss = np.random.SeedSequence(int(seed)).generate_state(max(m - 1, 1))
    rest = random_phase_realizations(b0, [int(s) for s in ss[: m - 1]])
    t = orthogonal_matrix(m, matrix) if isinstance(matrix, str) else np.asarray(matrix, complex)
    return OrthogonalMultisine((b0, *rest), t, names)
