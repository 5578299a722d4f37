"""Fixtures of the identification tests (data: :mod:`identify_support`)."""

from __future__ import annotations

import numpy as np
import pytest
from identify_support import BeamCase, make_case


@pytest.fixture(scope="session")
def beam_case() -> BeamCase:
    return make_case(np.arange(1.0, 500.0))
