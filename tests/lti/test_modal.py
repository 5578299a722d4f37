"""Block-diagonal (modal) realizations: same transfer function, bounded transformation.

Oracles: the frequency response of the original state space (``C (zI - A)^-1 B + D`` by an
LU solve, numpy) at points away from the poles, to 1e-10 relative; the eigenvalues of ``A``
(numpy) against those of the blocks; closed forms (the normal form of a 2x2 block,
``[[sigma, omega], [-omega, sigma]]`` with ``sigma +- j omega`` its eigenvalues; a Jordan
block cannot be split, Golub & Van Loan Sec. 7.6.3); each split's condition number bound,
checked on the returned transformation.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inferctl.errors import DataError, ShapeError
from inferctl.lti.modal import block_diagonal_schur, modal_realization


def _fr(A, B, C, D, z):
    n = A.shape[0]
    return np.array([C @ np.linalg.solve(zk * np.eye(n) - A, B) + D for zk in z])


def _rel(h, h0):
    return float(np.max(np.abs(h - h0)) / np.max(np.abs(h0)))


Z = np.exp(1j * np.linspace(0.01, 3.1, 37)) * 1.3  # off the unit circle: no pole hits a point


def _check(A, B, C, D, cond_max=1e8):
    r = modal_realization(A, B, C, D, cond_max=cond_max)
    assert _rel(_fr(r.A, r.B, r.C, r.D, Z), _fr(A, B, C, D, Z)) < 1e-10
    np.testing.assert_allclose(r.T @ r.T_inv, np.eye(A.shape[0]), atol=1e-9 * r.cond)
    lam = np.sort_complex(np.concatenate([b.eigenvalues for b in r.blocks]))
    np.testing.assert_allclose(lam, np.sort_complex(np.linalg.eigvals(A)), atol=1e-8)
    off = r.A.copy()
    for b in r.blocks:
        off[b.start:b.start + b.size, b.start:b.start + b.size] = 0.0
        blk = r.A[b.start:b.start + b.size, b.start:b.start + b.size]
        if b.kind == "complex":   # normal form, omega > 0
            assert blk[0, 0] == blk[1, 1] and blk[0, 1] == -blk[1, 0] and blk[0, 1] > 0
    assert np.all(off == 0.0)  # exactly block diagonal
    return r


def test_diagonalizable_system_splits_into_1x1_and_2x2_blocks():
    rng = np.random.default_rng(3)
    V = rng.standard_normal((5, 5))
    Lam = np.zeros((5, 5))
    Lam[:2, :2] = [[0.9, 0.2], [-0.2, 0.9]]
    Lam[2, 2], Lam[3, 3], Lam[4, 4] = 0.5, -0.3, 1.06
    A = V @ Lam @ np.linalg.inv(V)
    B, C, D = rng.standard_normal((5, 2)), rng.standard_normal((1, 5)), np.zeros((1, 2))
    r = _check(A, B, C, D)
    assert sorted(b.kind for b in r.blocks) == ["complex", "real", "real", "real"]
    (pair,) = [b for b in r.blocks if b.kind == "complex"]
    blk = r.A[pair.start:pair.start + 2, pair.start:pair.start + 2]
    np.testing.assert_allclose(blk, [[0.9, 0.2], [-0.2, 0.9]], atol=1e-12)  # closed form


def test_jordan_block_stays_one_cluster():
    A = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]])  # double integrator + pole
    B, C, D = np.array([[0.0], [1.0], [1.0]]), np.array([[1.0, 0.0, 1.0]]), np.zeros((1, 1))
    r = _check(A, B, C, D)
    assert sorted((b.kind, b.size) for b in r.blocks) == [("cluster", 2), ("real", 1)]


def test_close_eigenvalues_are_grouped_rather_than_blow_up_the_transform():
    eps = 1e-7  # two poles 1e-7 apart with a unit coupling: splitting needs ||X|| = 1e7
    A = np.array([[0.9, 1.0], [0.0, 0.9 + eps]])
    B, C, D = np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))
    assert [b.size for b in _check(A, B, C, D, cond_max=1e8).blocks] == [2]
    split = modal_realization(A, B, C, D, cond_max=1e16)   # allowed: split, cond ~ 1e14
    assert [b.size for b in split.blocks] == [1, 1] and split.cond > 1e12
    # the price: residues of 1e7 that cancel, the response loses digits (about cond * eps)
    assert float(np.max(np.abs(split.B * split.C.T))) > 1e6
    assert _rel(_fr(split.A, split.B, split.C, split.D, Z), _fr(A, B, C, D, Z)) < 1e-6


@pytest.mark.parametrize("cond_max", [1e2, 1e4, 1e8])
def test_each_split_respects_the_bound(cond_max):
    rng = np.random.default_rng(11)
    A = rng.standard_normal((12, 12)) / 4
    T, V, blocks = block_diagonal_schur(A, cond_max=cond_max)
    np.testing.assert_allclose(A @ V, V @ T, atol=1e-10 * np.linalg.norm(A) * np.linalg.cond(V))
    # the splits are [[I, X], [0, I]] in turn after an orthogonal Q: cond(V) <= prod of bounds
    assert np.linalg.cond(V) <= cond_max ** len(blocks) * (1 + 1e-8)
    assert sum(b for _, b in blocks) == 12


def test_bad_input_is_refused():
    with pytest.raises(ShapeError, match="square"):
        block_diagonal_schur(np.ones((2, 3)))
    with pytest.raises(DataError, match="NaN"):
        block_diagonal_schur(np.array([[np.nan]]))
    with pytest.raises(DataError, match="cond_max"):
        block_diagonal_schur(np.eye(2), cond_max=0.5)
    with pytest.raises(ShapeError, match="do not fit"):
        modal_realization(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1)))


@given(n=st.integers(1, 9), m=st.integers(1, 2), seed=st.integers(0, 2**31 - 1),
       radius=st.sampled_from([0.95, 1.0, 1.1]))
def test_property_same_transfer_function(n, m, seed, radius):
    """Random stable (radius < 1), marginal and unstable systems: the modal form is the same system."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= radius / max(float(np.max(np.abs(np.linalg.eigvals(A)))), 1e-12)
    B, C, D = rng.standard_normal((n, m)), rng.standard_normal((1, n)), rng.standard_normal((1, m))
    _check(A, B, C, D)
