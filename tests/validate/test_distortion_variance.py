"""Validation data widened by the nonlinear-distortion variance (issue 10, item 5).

Reference: closed form. Each line's covariance is multiplied by the larger ratio of its two
neighbouring detection lines; a line on the detection grid takes the ratio there or of the
line below (both are neighbours). The disturbance radii of eq. (6.31) scale with the square
root of the covariance eigenvalues, so they grow by sqrt(factor).
"""

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.validate.disturbance import (
    ValidationData,
    disturbance_model,
    with_distortion_variance,
)


def _data():
    om = 2 * np.pi * np.array([1.5, 2.5, 3.5])
    cov = np.stack([np.diag([1.0, 2.0, 0.0]) for _ in om]).astype(complex)
    return ValidationData("offset_grid", om, np.ones((3, 3), complex), cov, 10)


def test_factor_is_the_larger_neighbouring_ratio():
    d = _data()
    w = 2 * np.pi * np.array([1.0, 2.0, 3.0, 4.0])
    r = np.array([1.0, 9.0, 1.0, 4.0])
    out = with_distortion_variance(d, w, r)
    np.testing.assert_allclose(out.covariance[:, 0, 0].real, [9.0, 9.0, 4.0], rtol=0)
    np.testing.assert_allclose(out.covariance[:, 1, 1].real, [18.0, 18.0, 8.0], rtol=0)
    a = disturbance_model(d, rows=("z",), probability=0.99)
    b = disturbance_model(out, rows=("z",), probability=0.99)
    np.testing.assert_allclose(b.radius / a.radius, np.sqrt([9.0, 9.0, 4.0])[:, None], rtol=1e-12)


def test_bad_ratio_or_grid_is_an_error():
    d = _data()
    w = 2 * np.pi * np.array([1.0, 2.0, 3.0, 4.0])
    with pytest.raises(DataError, match=">= 1"):
        with_distortion_variance(d, w, np.array([1.0, 0.5, 1.0, 1.0]))
    with pytest.raises(DataError, match="increasing"):
        with_distortion_variance(d, w[::-1], np.ones(4))
