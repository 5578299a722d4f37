"""Suite-wide test settings.

Hypothesis runs derandomized (the same examples on every run and machine), so a CI result is
reproducible and a property failure can be replayed; no deadline, since a loaded 2-core CI
machine must not turn a correct but slow example into a failure (tests check correctness,
not speed).
"""

from hypothesis import settings

settings.register_profile("inferctl", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("inferctl")
