"""MIMO nominal designs on an identified model, graded on the twin (issue 20 item 4).

The chain of the method for ``a1, a3 / s1, s3``: orthogonal multisine experiments under
``K_exp`` (short record as ``test_mimo_fit.py``), the control-relevant RMFD fit, weights from the
measured plant FRF, ``K4_NP``/``K9_NP`` on the identified model.  References: internal
stability of the twin's exact linear closed loop (eigenvalues), and the criterion of the
designs on the twin computed two independent ways (exact linear model in state space and the
twin's exact modal FRF per frequency, at a grid containing the state-space peak: 1e-6, see
``tests/design/test_mimo_design.py``).
"""

from __future__ import annotations

import numpy as np
from mimo_support import identified_a1_a3

from inferctl.design.mimo_nominal import mimo_J9


def test_designs_on_the_identified_2x2_model_stabilize_the_twin():
    run = identified_a1_a3()
    ct, W, des = run.ct, run.W, run.des
    for Kf in (des.K4, des.K9):
        poles = np.linalg.eigvals(np.asarray(ct.linear_closed_loop(Kf).A))
        assert np.max(np.abs(poles)) < 1 - 1e-6
    ss = mimo_J9(ct.linear_model(), W, des.K9_s, n_z=1)
    f = np.unique(np.concatenate([np.geomspace(1.0, 499.0, 300), [ss.peak_hz]]))
    fr = mimo_J9(ct.frf(2 * np.pi * f), W, des.K9_s, n_z=1)
    assert np.isfinite(ss.value) and abs(fr.value / ss.value - 1) < 1e-6
    # the design model's criterion is the synthesis level; the twin's is larger (model error)
    assert des.criteria.J9_K9 <= des.synthesis9.gamma * (1 + 1e-6) < ss.value
