"""Time base as a type: continuous time or discrete time with a sampling time in seconds.

python-control encodes the time base in ``dt`` (0 continuous, ``True`` unspecified
discrete, float sampling time).  inferctl never passes that ambiguity on: inside the
package a time base is a :class:`Continuous` or a :class:`Discrete` with an explicit
``ts_s`` (sampling time in seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inferctl.errors import DataError


@dataclass(frozen=True)
class Continuous:
    """Continuous time (Laplace variable ``s``; frequency response at ``s = j*omega``)."""

    def to_control_dt(self) -> float:
        """Return python-control's ``dt`` for this time base (``0``)."""
        return 0.0

    def point(self, omega_rad_s: float | complex) -> complex:
        """Return the Laplace/z-domain point where a frequency ``omega_rad_s`` (rad/s) is evaluated."""
        return 1j * omega_rad_s

    @property
    def nyquist_rad_s(self) -> float:
        """Nyquist frequency in rad/s (infinite for continuous time)."""
        return math.inf


@dataclass(frozen=True)
class Discrete:
    """Discrete time with sampling time ``ts_s`` in seconds (``z = exp(j*omega*ts_s)``)."""

    ts_s: float

    def __post_init__(self) -> None:
        if not (isinstance(self.ts_s, (int, float)) and math.isfinite(self.ts_s) and self.ts_s > 0):
            raise DataError(f"Discrete time base needs a finite sampling time ts_s > 0 s, got {self.ts_s!r}")

    def to_control_dt(self) -> float:
        """Return python-control's ``dt`` for this time base (the sampling time in s)."""
        return float(self.ts_s)

    def point(self, omega_rad_s: float | complex) -> complex:
        """Return ``z = exp(j*omega*ts_s)`` for a frequency ``omega_rad_s`` in rad/s."""
        return complex(math.e ** (1j * omega_rad_s * self.ts_s))

    @property
    def fs_hz(self) -> float:
        """Sampling frequency in Hz."""
        return 1.0 / self.ts_s

    @property
    def nyquist_rad_s(self) -> float:
        """Nyquist frequency in rad/s."""
        return math.pi / self.ts_s


TimeBase = Continuous | Discrete


def timebase_of(sys: object) -> TimeBase:
    """Return the time base of a python-control system.

    Raises
    ------
    DataError
        If the system is discrete-time with an unspecified sampling time (``dt=True``).
    """
    dt = getattr(sys, "dt", 0)
    if dt is None or dt == 0:
        return Continuous()
    if dt is True:
        raise DataError(
            "system is discrete-time with unspecified sampling time (dt=True); "
            "give it an explicit sampling time in seconds"
        )
    return Discrete(float(dt))


def same_timebase(a: TimeBase, b: TimeBase, *, rtol: float = 1e-9) -> bool:
    """Return True if two time bases are equal (sampling times equal to ``rtol``)."""
    if isinstance(a, Continuous) and isinstance(b, Continuous):
        return True
    if isinstance(a, Discrete) and isinstance(b, Discrete):
        return math.isclose(a.ts_s, b.ts_s, rel_tol=rtol)
    return False
