"""Control-relevant coprime factors of data and models (thesis Sec. 4.3, eq. (4.8)).

With the co-inner left coprime factorization ``H = De^{-1} [Ne3, Ne2, Ne1]`` of
``H = [K1 V3, K2 V2, V1]`` (Def. 4.3) one has ``Ne2 = De K2 V2``, hence
``De + Ne2 V2^{-1} Gy = De (I + K2 Gy)`` and eq. (4.8) becomes::

    [Nz; Ny; D] = [Gz; Gy; I] (De + Ne2 V2^{-1} Gy)^{-1} = [Gz Si; Gy Si; Si] De^{-1},

with ``Si = (I + K2 Gy)^{-1}``.  ``[Gz Si; Gy Si; Si]`` is the closed-loop response from
``r_u`` to ``[z; y; u]`` (the third block column of eq. (3.13)), so the factors of the data
follow from the closed-loop FRF and ``De`` alone, without dividing by open-loop data.

Shapes are MIMO-ready: ``n_out`` outputs (``z`` then ``y``) and ``n_u`` inputs give factors
with ``n_out + n_u`` rows and ``n_u`` columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import ShapeError
from inferctl.lti.frd import FrequencyResponse

__all__ = ["CRFactors", "control_relevant_factors", "model_factors"]


@dataclass(frozen=True, eq=False)
class CRFactors:
    """Control-relevant coprime factors ``[Nz; Ny; D]`` on a grid, with the error weight.

    Attributes
    ----------
    data : FrequencyResponse
        Shape ``(n_out + n_u, n_u)``, outputs named ``N_<output>`` then ``D`` (``D<i>`` for
        ``n_u > 1``); covariance propagated from the closed-loop FRF when it had one.
    W : ndarray, shape (n_out + n_u, n_out + n_u)
        Output weight of the criterion (eq. (4.9)), ``diag(beta2, 1, 1)`` in Sec. 4.5.2.
    n_out : int
        Number of plant outputs (rows of ``[Gz; Gy]``).
    n_u : int
        Number of plant inputs.
    """

    data: FrequencyResponse
    W: NDArray[np.float64]
    n_out: int
    n_u: int

    @property
    def n_rows(self) -> int:
        """Rows of the factor: ``n_out + n_u``."""
        return self.n_out + self.n_u


def _weight_matrix(W: ArrayLike | None, n: int) -> NDArray[np.float64]:
    if W is None:
        return np.eye(n)
    Wa = as_array(W, "W")
    if Wa.ndim == 1:
        Wa = np.diag(Wa)
    if Wa.shape != (n, n):
        raise ShapeError(f"weight W must be {n}x{n} (or a diagonal of length {n}), got {Wa.shape}")
    return Wa


def _factor_names(outputs: tuple[str, ...], n_out: int, n_u: int) -> tuple[str, ...]:
    outs = tuple(f"N{o}" for o in outputs[:n_out])
    dnames = ("D",) if n_u == 1 else tuple(f"D{i}" for i in range(n_u))
    names = outs + dnames
    return names if len(set(names)) == len(names) else ()


def control_relevant_factors(
    cl_frf: FrequencyResponse,
    De: FrequencyResponse,
    *,
    W: ArrayLike | None = None,
    input_name: str = "r_u",
) -> CRFactors:
    """Control-relevant coprime factors of closed-loop data, eq. (4.8), with covariance.

    Parameters
    ----------
    cl_frf : FrequencyResponse
        Closed-loop response from ``r_u`` to ``[z; y; u]`` (``[Gz Si; Gy Si; Si]``), shape
        ``(n_out + n_u, n_u)``; if it has more inputs (e.g. the nine-block ``[r_z, r_y,
        r_u]``), the inputs named ``input_name`` (or starting with it) are selected.
        Its covariance, if present, is propagated.
    De : FrequencyResponse
        Denominator ``De`` (``n_u x n_u``) of the co-inner LCF of ``[K1 V3, K2 V2, V1]``,
        on the same grid.
    W : array_like, optional
        Output weight ``W`` of eq. (4.9) (matrix or its diagonal; default identity).
    input_name : str
        Name of the ``r_u`` input(s) in ``cl_frf``.

    Returns
    -------
    CRFactors
        ``[Nz; Ny; D] = cl_frf @ De^{-1}`` and ``cov(vec F_k) = T_k cov(vec X_k) T_k^H``
        with ``T_k = I kron De_k^{-T}`` (row-major vectorization, exact linear map).

    Raises
    ------
    ShapeError
        If shapes do not fit, printing them.
    DataError
        If the grids or time bases differ.
    """
    n_u = De.shape[0]
    if De.shape != (n_u, n_u):
        raise ShapeError(f"De must be square (n_u x n_u), got {De.shape}")
    X = cl_frf
    if X.shape[1] != n_u:
        cols = [i for i, nm in enumerate(X.inputs) if nm == input_name or nm.startswith(input_name)]
        if len(cols) != n_u:
            raise ShapeError(
                f"closed-loop FRF has inputs {list(X.inputs)} (shape {X.shape}); expected {n_u} "
                f"column(s) from {input_name!r} to match De of shape {De.shape}"
            )
        X = X.sel(slice(None), cols)
    n_rows = X.shape[0]
    n_out = n_rows - n_u
    if n_out < 1:
        raise ShapeError(
            f"closed-loop FRF must have outputs [z; y; u] (n_out + n_u rows), got {X.shape}"
        )
    X.at_grid_of(De)
    Dinv = np.linalg.inv(De.data)  # (n_freq, n_u, n_u)
    F = X.data @ Dinv
    cov = None
    if X.covariance is not None:
        # vec_r(X M) = (I_p kron M^T) vec_r(X) for row-major vectorization.
        T = np.einsum("ab,kij->kaibj", np.eye(n_rows), np.swapaxes(Dinv, 1, 2)).reshape(
            X.n_freq, n_rows * n_u, n_rows * n_u
        )
        cov = T @ X.covariance @ np.conj(np.swapaxes(T, 1, 2))
    data = FrequencyResponse(
        X.omega_rad_s,
        F,
        _factor_names(X.outputs, n_out, n_u),
        X.inputs,
        X.timebase,
        cov,
    )
    return CRFactors(data, _weight_matrix(W, n_rows), n_out, n_u)


def model_factors(
    G: FrequencyResponse | control.LTI,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike = 1.0,
    *,
    n_y: int | None = None,
) -> FrequencyResponse:
    """Control-relevant factors of a model, eq. (4.8): ``[G; I] (De + Ne2 V2^{-1} Gy)^{-1}``.

    Used to compare model and data (Fig. 4.13).

    Parameters
    ----------
    G : FrequencyResponse or control.LTI
        Plant ``[Gz; Gy]`` (``n_out x n_u``); an LTI system is evaluated on the grid of ``De``.
    De, Ne2 : FrequencyResponse
        Co-inner LCF blocks on the grid: ``De`` is ``n_u x n_u``, ``Ne2`` is ``n_u x n_y``.
    V2 : array_like
        Constant input weight ``V2`` (scalar or ``n_y x n_y``).
    n_y : int, optional
        Number of measured outputs (last rows of ``G``); default ``Ne2.shape[1]``.

    Returns
    -------
    FrequencyResponse
        ``[Nz; Ny; D]`` of the model on the grid, shape ``(n_out + n_u, n_u)``.

    Raises
    ------
    ShapeError
        If the shapes of ``G``, ``De``, ``Ne2`` or ``V2`` do not fit.
    DataError
        If the grids differ.
    """
    Gf = G if isinstance(G, FrequencyResponse) else FrequencyResponse.from_system(G, De.omega_rad_s)
    Gf.at_grid_of(De)
    De.at_grid_of(Ne2)
    n_out, n_u = Gf.shape
    ny = Ne2.shape[1] if n_y is None else int(n_y)
    if De.shape != (n_u, n_u) or Ne2.shape != (n_u, ny) or ny > n_out:
        raise ShapeError(
            f"shapes do not fit: G {Gf.shape}, De {De.shape} (want {n_u}x{n_u}), "
            f"Ne2 {Ne2.shape} (want {n_u}x{ny})"
        )
    V2a = np.atleast_2d(as_array(V2, "V2"))
    if V2a.shape == (1, 1):
        V2a = V2a[0, 0] * np.eye(ny)
    if V2a.shape != (ny, ny):
        raise ShapeError(f"V2 must be scalar or {ny}x{ny}, got {V2a.shape}")
    Gy = Gf.data[:, n_out - ny :, :]
    den = De.data + Ne2.data @ np.linalg.solve(V2a, Gy)
    top = np.concatenate([Gf.data, np.broadcast_to(np.eye(n_u), (Gf.n_freq, n_u, n_u))], axis=1)
    F = top @ np.linalg.inv(den)
    return Gf.with_data(F, outputs=_factor_names(Gf.outputs, n_out, n_u), inputs=Gf.inputs)
