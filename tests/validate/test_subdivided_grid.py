"""The truth-check grid of issue 16 item 4: ``factor`` points per interval between lines."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.validate.api import subdivided_grid_hz


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(1, 500_000), min_size=2, max_size=40, unique=True),
       st.integers(1, 12))
def test_contains_lines_and_cuts_every_interval(mhz, factor):
    # lines are harmonics of 1/T: multiples of 1 mHz here (T up to 1000 s)
    freqs = [m * 1e-3 for m in mhz]
    f = np.unique(np.array(freqs))
    g = subdivided_grid_hz(np.array(freqs), factor)
    assert g.size == factor * (f.size - 1) + 1          # exact count
    assert np.all(np.diff(g) > 0)                        # sorted, no duplicates
    assert np.isin(f, g).all()                           # every line is a grid point
    # each interval is cut into equal pieces: spacing = interval / factor (rounding of a sum)
    idx = np.searchsorted(g, f)
    for i in range(f.size - 1):
        seg = np.diff(g[idx[i]:idx[i + 1] + 1])
        np.testing.assert_allclose(seg, (f[i + 1] - f[i]) / factor, rtol=1e-9, atol=1e-12)
