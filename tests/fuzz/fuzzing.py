"""Shared settings of the fuzz tests: example count from ``INFERCTL_FUZZ_EXAMPLES``.

The suite runs a bounded number of examples; a long run sets e.g.
``INFERCTL_FUZZ_EXAMPLES=10000``.  With ``INFERCTL_FUZZ_COUNT=1`` a non-inferctl exception
is counted (printed at the end) instead of failing the test, to report how many there were.
"""

import os
import traceback
from collections import Counter

from hypothesis import HealthCheck, settings

from inferctl.errors import InferctlError

N_EXAMPLES = int(os.environ.get("INFERCTL_FUZZ_EXAMPLES", "60"))
COUNT_ONLY = os.environ.get("INFERCTL_FUZZ_COUNT", "") == "1"
FOUND: Counter = Counter()

FUZZ = settings(max_examples=N_EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                       HealthCheck.data_too_large, HealthCheck.filter_too_much])


def expect_clean(call, *args, **kwargs):
    """Run ``call``: a result, or an inferctl error with a message; anything else fails.

    Returns the result, or the inferctl error.
    """
    try:
        return call(*args, **kwargs)
    except InferctlError as exc:
        if not str(exc).strip():
            raise AssertionError("an inferctl error without a message") from exc
        return exc
    except Exception as exc:
        if COUNT_ONLY:
            where = traceback.extract_tb(exc.__traceback__)[-1]
            FOUND[f"{type(exc).__name__} at {where.filename.rsplit('/', 1)[-1]}:{where.lineno}"] += 1
            return exc
        raise
