"""Peak refinement of grid criteria on a plant that can be evaluated anywhere.

Reference: the resonance peak of 1/(s^2/w0^2 + 2 zeta s/w0 + 1) is 1/(2 zeta sqrt(1 - zeta^2))
at w0 sqrt(1 - 2 zeta^2) (closed form).
"""

import control
import numpy as np

from inferctl.design.evaluate import refined_criterion
from inferctl.lti.frd import FrequencyResponse


def test_refinement_finds_a_peak_between_grid_points():
    zeta, w0 = 2e-3, 2 * np.pi * 37.3
    G = control.tf([w0**2], [1, 2 * zeta * w0, w0**2])
    grid = 2 * np.pi * np.arange(1.0, 100.0)  # 1 Hz grid: the 37.3 Hz peak falls between points

    def evaluate(om):
        return FrequencyResponse.from_system(G, om)

    def crit(frd):
        return np.abs(frd.data[:, 0, 0])

    coarse = float(np.max(crit(evaluate(grid))))
    exact = 1 / (2 * zeta * np.sqrt(1 - zeta**2))
    refined = refined_criterion(crit, evaluate(grid), evaluate, n_fine=400)
    assert coarse < 0.5 * exact
    assert abs(refined - exact) / exact < 2e-3
    assert refined <= exact * (1 + 1e-12)
