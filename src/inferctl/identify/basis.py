"""Orthonormal polynomial basis on the data (the well-conditioned basis of thesis Sec. 4.4).

The control-relevant fit (thesis Sec. 4.4, eq. (4.10)) is a least-squares problem in the
coefficients of the polynomials ``A, B, C`` of the RMFD.  Written in monomials ``1, xi,
xi**2, ...`` on the unit circle or the imaginary axis, the regression matrix has a
condition number that grows exponentially with the degree, which is why the thesis relies
on the algorithm of its reference [34]: polynomials that are orthonormal with respect to a
data-dependent discrete inner product on the frequency grid.

Here the basis ``phi_0, ..., phi_n`` is built by the Arnoldi (Stieltjes) recursion on the
grid points ``xi_k`` (``z_k = exp(j w_k ts)`` or ``s_k = j w_k``), orthonormal for the
*real* inner product::

    <p, q> = sum_k omega_k Re(conj(p(xi_k)) q(xi_k)),

which equals one half of the complex inner product on the point set closed under
conjugation ``{xi_k} U {conj(xi_k)}``.  Multiplication by ``xi`` maps real-coefficient
polynomials to real-coefficient polynomials, so the Hessenberg recurrence matrix ``H``
is real and every ``phi_j`` has real coefficients: the fitted model is a real system.

The recurrence ``xi phi_j = sum_{i <= j+1} H[i, j] phi_i`` is stored, so that the basis can be
evaluated at other points, converted to monomials, and, most importantly, turned into a
state-space realization with a "comrade" (Hessenberg-plus-rank-one) state matrix
(:meth:`OrthonormalBasis.realize`), which stays well conditioned where monomial
(companion) realizations do not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError

__all__ = ["OrthonormalBasis", "arnoldi_basis", "monomial_values"]


@dataclass(frozen=True, eq=False)
class OrthonormalBasis:
    """Real-coefficient polynomials orthonormal on a weighted grid, with their recurrence.

    Attributes
    ----------
    points : ndarray, shape (n_points,)
        Grid points ``xi_k`` (complex).
    weights : ndarray, shape (n_points,)
        Non-negative weights ``omega_k`` of the inner product.
    hessenberg : ndarray, shape (degree + 1, degree)
        Real upper-Hessenberg recurrence ``xi phi_j = sum_i H[i, j] phi_i``.
    values : ndarray, shape (n_points, degree + 1)
        ``phi_j(xi_k)``.
    phi0 : float
        The constant ``phi_0``.
    """

    points: NDArray[np.complex128]
    weights: NDArray[np.float64]
    hessenberg: NDArray[np.float64]
    values: NDArray[np.complex128]
    phi0: float

    @property
    def degree(self) -> int:
        """Highest degree ``n`` of the basis."""
        return int(self.hessenberg.shape[1])

    def evaluate(self, x: ArrayLike) -> NDArray[np.complex128]:
        """Evaluate ``phi_0..phi_n`` at new points by the stored recurrence.

        Parameters
        ----------
        x : array_like, shape (m,)
            Points (complex).

        Returns
        -------
        ndarray, shape (m, degree + 1)
        """
        xv = as_array(x, "x", ndim=1, dtype=complex)
        H = self.hessenberg
        n = self.degree
        out = np.empty((xv.size, n + 1), dtype=complex)
        out[:, 0] = self.phi0
        for j in range(n):
            v = xv * out[:, j] - out[:, : j + 1] @ H[: j + 1, j]
            out[:, j + 1] = v / H[j + 1, j]
        return out

    def monomial_matrix(self) -> NDArray[np.float64]:
        """Return ``T`` with ``phi_j(x) = sum_i T[i, j] x**i`` (lowest degree first).

        Returns
        -------
        ndarray, shape (degree + 1, degree + 1)
            Upper-triangular change of basis to monomials.

        Notes
        -----
        Conversion to monomials is inherently ill-conditioned at high degree; use it for
        display or low orders only.  For models use :meth:`realize`.
        """
        n = self.degree
        H = self.hessenberg
        T = np.zeros((n + 1, n + 1))
        T[0, 0] = self.phi0
        for j in range(n):
            v = np.zeros(n + 1)
            v[1:] = T[:-1, j]  # multiply by x
            v -= T[:, : j + 1] @ H[: j + 1, j]
            T[:, j + 1] = v / H[j + 1, j]
        return T

    def to_monomial(self, coeffs: ArrayLike) -> NDArray[np.float64]:
        """Monomial coefficients (lowest degree first) of ``sum_j coeffs[..., j] phi_j``.

        Parameters
        ----------
        coeffs : array_like, shape (..., degree + 1)
            Basis coefficients.

        Returns
        -------
        ndarray, shape (..., degree + 1)
            Monomial coefficients (ill-conditioned at high degree; see :meth:`monomial_matrix`).
        """
        c = as_array(coeffs, "coeffs")
        if c.shape[-1] != self.degree + 1:
            raise ShapeError(
                f"coeffs must have {self.degree + 1} entries in the last axis, got {c.shape}"
            )
        return c @ self.monomial_matrix().T

    def realize(
        self, numerators: ArrayLike, denominator: ArrayLike
    ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """State-space realization of ``[num_1; ...; num_p] / den`` from basis coefficients.

        With ``Phi(xi) = [phi_0..phi_{n-1}]``, the Arnoldi relation
        ``xi Phi = Phi H_n + h phi_n e_n^T`` and ``den = a_n phi_n + Phi a`` give
        ``Phi / den = (h / a_n) e_n^T (xi I - A_c)^{-1}`` with the comrade matrix
        ``A_c = H_n - (h / a_n) a e_n^T``.  The transposed (observer) form is returned:
        ``A = A_c^T``, ``B = (h / a_n) e_n``, ``C[r] = b_r[:n] - (b_r[n] / a_n) a``,
        ``D[r] = b_r[n] / a_n``.

        Parameters
        ----------
        numerators : array_like, shape (p, degree + 1)
            Basis coefficients of the numerator polynomials (degree <= n).
        denominator : array_like, shape (degree + 1,)
            Basis coefficients of the denominator (exact degree n: ``den[n] != 0``).

        Returns
        -------
        A, B, C, D : ndarray
            Shapes ``(n, n)``, ``(n, 1)``, ``(p, n)``, ``(p, 1)`` (real), in the variable
            ``xi`` of the grid (``z`` for discrete time, ``s`` for continuous time).
        """
        n = self.degree
        num = as_array(numerators, "numerators")
        if num.ndim == 1:
            num = num[None, :]
        den = as_array(denominator, "denominator", ndim=1)
        if num.shape[1] != n + 1 or den.shape[0] != n + 1:
            raise ShapeError(
                f"numerators must have shape (p, {n + 1}) and denominator ({n + 1},), got "
                f"{num.shape} and {den.shape}"
            )
        an = den[n]
        if an == 0:
            raise DataError("denominator has degree < n (leading basis coefficient is 0)")
        h = self.hessenberg[n, n - 1] if n > 0 else 1.0
        a = den[:n]
        e = np.zeros(n)
        if n > 0:
            e[n - 1] = 1.0
        Ac = self.hessenberg[:n, :n] - (h / an) * np.outer(a, e)
        A = Ac.T.copy()
        B = ((h / an) * e)[:, None]
        D = (num[:, n] / an)[:, None]
        C = num[:, :n] - np.outer(num[:, n] / an, a)
        return A, B, C, D


def arnoldi_basis(points: ArrayLike, weights: ArrayLike, degree: int) -> OrthonormalBasis:
    """Build real-coefficient orthonormal polynomials on a weighted grid (Arnoldi/Stieltjes).

    Classical Gram-Schmidt with one re-orthogonalization (CGS2), vectorized over the grid.

    Parameters
    ----------
    points : array_like, shape (n_points,)
        Grid points ``xi_k`` (``exp(j w_k ts)`` or ``j w_k``; real points are allowed).
    weights : array_like, shape (n_points,)
        Non-negative weights ``omega_k`` (at least one positive).
    degree : int
        Highest degree ``n``.

    Returns
    -------
    OrthonormalBasis
        ``phi_0 .. phi_n`` on the grid with their recurrence.

    Raises
    ------
    DataError
        If the weighted grid cannot carry ``degree + 1`` independent real polynomials
        (too few points with positive weight), or the weights are invalid.
    """
    xi = as_array(points, "points", ndim=1, dtype=complex)
    om = as_array(weights, "weights", ndim=1, shape=(xi.size,))
    if np.any(om < 0) or not np.any(om > 0):
        raise DataError("basis weights must be non-negative with at least one positive entry")
    n = int(degree)
    if n < 0:
        raise DataError(f"degree must be >= 0, got {degree}")
    Q = np.empty((xi.size, n + 1), dtype=complex)
    H = np.zeros((n + 1, n))
    phi0 = 1.0 / np.sqrt(np.sum(om))
    Q[:, 0] = phi0
    scale = np.sqrt(np.sum(om * np.abs(xi) ** 2) / np.sum(om)) or 1.0
    for j in range(n):
        v = xi * Q[:, j]
        Qj = Q[:, : j + 1]
        for _ in range(2):
            h = np.real(Qj.conj().T @ (om * v))
            v = v - Qj @ h
            H[: j + 1, j] += h
        nrm = np.sqrt(np.sum(om * np.abs(v) ** 2))
        if not np.isfinite(nrm) or nrm <= 1e-13 * scale:
            raise DataError(
                f"the weighted grid ({int(np.sum(om > 0))} points with positive weight) cannot "
                f"carry orthonormal polynomials up to degree {n} (breakdown at degree {j + 1}); "
                "lower the order or use more frequencies"
            )
        H[j + 1, j] = nrm
        Q[:, j + 1] = v / nrm
    return OrthonormalBasis(xi, om, H, Q, float(phi0))


def monomial_values(points: ArrayLike, degree: int) -> NDArray[np.complex128]:
    """Monomials ``xi**j`` on the grid (for comparing condition numbers only, never for fitting).

    Parameters
    ----------
    points : array_like, shape (n_points,)
        Grid points.
    degree : int
        Highest degree.

    Returns
    -------
    ndarray, shape (n_points, degree + 1)
    """
    xi = as_array(points, "points", ndim=1, dtype=complex)
    return np.asarray(xi[:, None] ** np.arange(int(degree) + 1)[None, :], dtype=complex)
