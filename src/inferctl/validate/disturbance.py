r"""Validation data sets and the deterministic disturbance model (thesis Sec. 6.2.1, eq. 6.28-6.39).

A validation data set is one periodic closed-loop experiment excited on ``r_u``: per frequency
``omega_i`` the measured output spectrum vector ``[z; y; u]`` divided by the exact excitation
spectrum (the ``r_u`` column of the closed loop, eq. 3.11), averaged over the ``M`` kept
periods (eq. 6.34), with the covariance of that average estimated from the period-to-period
variation (eq. 6.33 divided by ``M``: averaging ``M`` periods is the ``alpha = sqrt(M)`` of
eq. 6.39).

The disturbance model (Def. 6.2, eq. 6.29-6.32) of a selection of rows: the eigendecomposition
``C = T_v Lambda T_v^*`` (6.30) decorrelates the rows, and each rotated component ``q`` gets the
radius ``vbar_q = sqrt(lambda_q chi2_{2}(p) / 2)`` (6.31): for circular complex normal noise
``2 |V_q|^2 / lambda_q`` is chi-square with two degrees of freedom, so ``|V_q| <= vbar_q`` with
probability ``p``.  The thesis applies ``p`` to each component; ``simultaneous=True`` uses
``p^(1/n)`` per component so that the whole box holds with probability ``p``.

A singular covariance is valid (noise-free data, or a row that is a noise-free combination of
others, like ``K y + u = r`` in closed loop): its zero eigenvalues give zero radii.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.experiment.frf import ClosedLoopFRF, spectra
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import validate_record

__all__ = [
    "ROWS",
    "DisturbanceModel",
    "ValidationData",
    "chi2_radius_factor",
    "disturbance_model",
    "validation_data",
    "validation_data_from_record",
    "with_distortion_variance",
]

#: Row names of a validation data set's column (outputs of the closed loop).
ROWS: tuple[str, ...] = ("z", "y", "u")

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ValidationData:
    """One validation data set: averaged closed-loop column and the covariance of the average.

    Attributes
    ----------
    name : str
        Data set name (e.g. ``"new_phases"``).
    omega_rad_s : ndarray, shape (F,)
        Excited frequencies in rad/s (the data set's own grid).
    column : ndarray, shape (F, 3)
        ``[z; y; u] / r_u`` averaged over the periods (eq. 6.34), rows :data:`ROWS`.
    covariance : ndarray, shape (F, 3, 3)
        Covariance of ``column`` (eq. 6.33 divided by ``n_periods``).
    n_periods : int
        Number ``M`` of averaged periods.
    """

    name: str
    omega_rad_s: FArray
    column: CArray
    covariance: CArray
    n_periods: int

    @property
    def freqs_hz(self) -> FArray:
        """Grid in Hz."""
        return self.omega_rad_s / (2 * np.pi)

    def shaped(self, shaping: CArray) -> ValidationData:
        """Rows scaled by a known per-frequency diagonal (e.g. ``[alpha W1, W1, 1]``).

        Parameters
        ----------
        shaping : ndarray, shape (F, 3)
            Row scaling per frequency.

        Returns
        -------
        ValidationData
        """
        s = as_array(shaping, "shaping", shape=(self.omega_rad_s.size, 3), dtype=complex)
        cov = s[:, :, None] * self.covariance * np.conj(s[:, None, :])
        return ValidationData(self.name, self.omega_rad_s, self.column * s, cov, self.n_periods)


def _check_column(name: str, omega: FArray, col: CArray, cov: CArray, m: int) -> None:
    if m < 2:
        raise DataError(
            f"data set {name!r} averages {m} period(s); at least 2 are needed for the "
            "covariance of the disturbance model (eq. 6.33)")
    for what, arr in (("column", col), ("covariance", cov)):
        bad = ~np.isfinite(arr)
        if np.any(bad):
            k = int(np.argwhere(bad)[0][0])
            raise DataError(f"data set {name!r}: {what} has NaN/inf (first at "
                            f"{omega[k] / (2 * np.pi):.6g} Hz)")
    herm = np.max(np.abs(cov - np.conj(np.swapaxes(cov, 1, 2))), initial=0.0)
    scale = np.max(np.abs(cov), initial=0.0)
    if herm > 1e-9 * max(scale, 1e-300):
        raise DataError(f"data set {name!r}: covariance is not Hermitian (deviation {herm:.3g})")


def with_distortion_variance(data: ValidationData, omega_rad_s: ArrayLike,
                             ratio: ArrayLike) -> ValidationData:
    """Widen a data set's covariance by a ``(noise + distortion) / noise`` variance ratio.

    The disturbance model of Def. 6.2 then bounds noise *and* the stochastic nonlinear
    distortions of that realization (Pintelon and Schoukens 2012, Sec. 3.4): per line of the
    data set, the covariance is multiplied by the ratio of the nearest lines of ``omega_rad_s``
    (the larger of the two neighbours, so a narrow distortion peak is not interpolated away).

    Parameters
    ----------
    data : ValidationData
        The data set (its covariance from the period-to-period variation: noise only).
    omega_rad_s : array_like, shape (K,)
        Increasing grid of ``ratio`` (rad/s), e.g. the detection experiment's lines.
    ratio : array_like, shape (K,)
        Variance ratio ``>= 1`` per line for an FRF of ``data.n_periods`` periods.

    Returns
    -------
    ValidationData
        The same data set with the widened covariance.

    Raises
    ------
    DataError
        For a grid that is not increasing, or a ratio below 1 or not finite.
    """
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    r = as_array(ratio, "ratio", shape=(w.size,))
    if w.size < 2 or np.any(np.diff(w) <= 0):
        raise DataError("omega_rad_s must be increasing with at least two lines")
    if not np.all(np.isfinite(r)) or np.any(r < 1):
        raise DataError("ratio must be finite and >= 1 on every line")
    k = np.clip(np.searchsorted(w, data.omega_rad_s), 1, w.size - 1)
    factor = np.maximum(r[k - 1], r[k])
    return ValidationData(data.name, data.omega_rad_s, data.column,
                          data.covariance * factor[:, None, None], data.n_periods)


def validation_data(frf: ClosedLoopFRF, multisine: Multisine, name: str) -> ValidationData:
    """Build a validation data set from a closed-loop FRF and the excitation that produced it.

    Parameters
    ----------
    frf : ClosedLoopFRF
        From :func:`inferctl.experiment.frf.closed_loop_frf` with ``excitation="r_u"``.
    multisine : Multisine
        The excitation of the experiment: its grid must be the FRF's grid.
    name : str
        Data set name.

    Returns
    -------
    ValidationData

    Raises
    ------
    DataError
        Excitation not on ``r_u``; grid of the FRF not the excitation's (the message prints the
        first mismatch); fewer than two periods; NaN/inf.
    """
    if frf.excitation != "r_u":
        raise DataError(f"data set {name!r} is excited on {frf.excitation!r}; validation needs r_u")
    w, wm = frf.omega_rad_s, multisine.omega_rad_s
    if w.shape != wm.shape or not np.allclose(w, wm, rtol=1e-9, atol=0):
        k = 0 if w.shape != wm.shape else int(np.argmax(~np.isclose(w, wm, rtol=1e-9, atol=0)))
        raise DataError(
            f"data set {name!r}: its frequency grid ({w.size} lines, e.g. "
            f"{w[min(k, w.size - 1)] / (2 * np.pi):.6g} Hz) does not match its excitation "
            f"({wm.size} lines, e.g. {wm[min(k, wm.size - 1)] / (2 * np.pi):.6g} Hz); pass the "
            "multisine that produced the record")
    cl = frf.closed_loop
    if cl.covariance is None:
        raise DataError(f"data set {name!r} has no covariance (needs >= 2 periods)")
    col = np.asarray(cl.data)[:, :, 0]
    cov = np.asarray(cl.covariance)
    _check_column(name, w, col, cov, frf.n_periods_used)
    return ValidationData(name, np.asarray(w, dtype=float), col, cov, frf.n_periods_used)


def validation_data_from_record(record: object, multisine: Multisine, name: str, *,
                                n_transient: int, off_grid_tol: float = 1e-9) -> ValidationData:
    """Build a validation data set directly from a periodic closed-loop record (``r_u`` excited).

    Recomputes the period-wise spectra (eq. 2.4) of ``r_u, z, y, u``; the excitation must put
    (numerically) all its energy on the multisine's lines.

    Parameters
    ----------
    record : Record
        Object with ``ts_s, r_z, r_y, r_u, u, y, z`` (equal lengths, an integer number of
        periods).
    multisine : Multisine
        The excitation.
    name : str
        Data set name.
    n_transient : int
        Leading periods to drop.
    off_grid_tol : float
        Largest admissible fraction of the excitation energy off the multisine grid.

    Returns
    -------
    ValidationData

    Raises
    ------
    DataError
        Unequal record lengths, NaN, a record that is not an integer number of periods, fewer
        than two kept periods, or an excitation with energy off the multisine grid (relative
        energy above ``off_grid_tol``: the data set's grid does not match its excitation).
    """
    rec = validate_record(record, name=f"data set {name!r}")
    n_per = multisine.period_samples
    sig = np.column_stack([rec.r_u, rec.z, rec.y, rec.u])
    full = spectra(sig[:, :1], n_per, np.arange(n_per // 2 + 1), n_transient, periodicity="ignore",
                   name=f"data set {name!r}")
    power = np.abs(full.mean[:, 0]) ** 2
    off = np.ones(power.size, bool)
    off[multisine.harmonics] = False
    ratio = float(power[off].sum() / max(power.sum(), 1e-300))
    if ratio > off_grid_tol:
        k = int(np.argmax(np.where(off, power, -1.0)))
        raise DataError(
            f"data set {name!r}: the excitation r_u has {ratio:.3g} of its energy off the "
            f"multisine's grid (largest at {k / (n_per * rec.ts_s):.6g} Hz); the grid does not "
            "match the excitation")
    sp = spectra(sig, n_per, multisine.harmonics, n_transient, periodicity="ignore",
                 name=f"data set {name!r}")
    r = sp.mean[:, 0]
    col = sp.mean[:, 1:] / r[:, None]
    cov = sp.covariance[:, 1:, 1:] / (np.abs(r) ** 2)[:, None, None]
    _check_column(name, multisine.omega_rad_s, col, cov, sp.n_periods_used)
    return ValidationData(name, multisine.omega_rad_s, col, cov, sp.n_periods_used)


# ---------------------------------------------------------------------------- disturbance model
def chi2_radius_factor(probability: float, n_components: int = 1, *, simultaneous: bool = False) -> float:
    """``sqrt(chi2_2(p) / 2)``: radius of one rotated component per unit standard deviation (6.31).

    Parameters
    ----------
    probability : float
        Level ``p`` in (0, 1).
    n_components : int
        Number of components of the box.
    simultaneous : bool
        Use ``p^(1/n)`` per component (box probability ``p``).

    Returns
    -------
    float

    Raises
    ------
    DataError
        If ``probability`` is not in (0, 1).
    """
    p = float(probability)
    if not 0.0 < p < 1.0:
        raise DataError(f"probability must lie in (0, 1), got {probability!r}")
    pc = p ** (1.0 / n_components) if simultaneous else p
    return float(np.sqrt(stats.chi2.ppf(pc, 2) / 2.0))


@dataclass(frozen=True, eq=False)
class DisturbanceModel:
    """Deterministic disturbance model of selected rows (Def. 6.2, eq. 6.29-6.32).

    Attributes
    ----------
    rows : tuple of str
        Selected rows of the data set's column.
    Tv : ndarray, shape (F, n, n)
        Unitary eigenvectors of the covariance (6.30), columns sorted by decreasing eigenvalue.
    eigenvalues : ndarray, shape (F, n)
        ``Lambda_v`` (clipped at zero).
    radius : ndarray, shape (F, n)
        ``vbar`` (6.31).
    probability : float
        Probability level ``p``.
    simultaneous : bool
        Whether ``p`` holds for the whole box (else per component, as in the thesis).
    """

    rows: tuple[str, ...]
    Tv: CArray
    eigenvalues: FArray
    radius: FArray
    probability: float
    simultaneous: bool

    def contains(self, noise: ArrayLike) -> NDArray[np.bool_]:
        """Per frequency and component: ``|(T_v^* noise)_q| <= vbar_q``.

        Parameters
        ----------
        noise : array_like, shape (F, n)
            A noise realization of the selected rows.

        Returns
        -------
        ndarray of bool, shape (F, n)
        """
        v = as_array(noise, "noise", shape=self.radius.shape, dtype=complex)
        rot = np.einsum("fqi,fq->fi", np.conj(self.Tv), v)
        return np.asarray(np.abs(rot) <= self.radius)


def disturbance_model(data: ValidationData, rows: tuple[str, ...] = ROWS, *,
                      probability: float = 0.99, simultaneous: bool = False,
                      psd_tol: float = 1e-9) -> DisturbanceModel:
    """Disturbance model of the rows ``rows`` of a data set (eq. 6.29-6.32).

    Parameters
    ----------
    data : ValidationData
        The data set (its covariance is that of the average: the ``sqrt(M)`` effect, 6.39).
    rows : tuple of str
        Subset of :data:`ROWS` (``("y", "u")`` for ``Delta_u``, ``("z",)`` for ``Delta_z``).
    probability : float
        Probability level ``p`` in (0, 1) (thesis: 0.99).
    simultaneous : bool
        Box probability ``p`` instead of ``p`` per component.
    psd_tol : float
        Eigenvalues below ``-psd_tol * max eigenvalue`` are an error; smaller negative ones
        (rounding) are set to zero.

    Returns
    -------
    DisturbanceModel

    Raises
    ------
    DataError
        Unknown rows, or a covariance that is not positive semidefinite.
    """
    idx = []
    for r in rows:
        if r not in ROWS:
            raise ShapeError(f"rows must be a subset of {ROWS}, got {rows}")
        idx.append(ROWS.index(r))
    C = data.covariance[:, idx][:, :, idx]
    C = 0.5 * (C + np.conj(np.swapaxes(C, 1, 2)))
    lam, T = np.linalg.eigh(C)  # ascending
    lam, T = lam[:, ::-1], T[:, :, ::-1]
    top = np.maximum(lam[:, :1], 0.0)
    if np.any(lam < -psd_tol * np.maximum(top, 1e-300)):
        k = int(np.argwhere(lam < -psd_tol * np.maximum(top, 1e-300))[0][0])
        raise DataError(f"data set {data.name!r}: covariance of rows {rows} is not positive "
                        f"semidefinite at {data.freqs_hz[k]:.6g} Hz (eigenvalue {lam[k].min():.3g})")
    lam = np.maximum(lam, 0.0)
    fac = chi2_radius_factor(probability, len(idx), simultaneous=simultaneous)
    return DisturbanceModel(tuple(rows), T, lam, fac * np.sqrt(lam), float(probability),
                            bool(simultaneous))
