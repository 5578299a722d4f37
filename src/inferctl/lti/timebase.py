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

__all__ = ["Continuous", "Discrete", "TimeBase", "same_timebase", "timebase_of"]


@dataclass(frozen=True)
class Continuous:
    """Continuous time (Laplace variable ``s``; frequency response at ``s = j*omega``).

    Attributes
    ----------
    nyquist_rad_s : float
        ``inf``.
    """

    def to_control_dt(self) -> float:
        """Return python-control's ``dt`` for this time base.

        Returns
        -------
        float
            ``0``.
        """
        return 0.0

    def point(self, omega_rad_s: float | complex) -> complex:
        """Return the Laplace point ``s = j omega`` where a frequency is evaluated.

        Parameters
        ----------
        omega_rad_s : float or complex
            Frequency in rad/s.

        Returns
        -------
        complex
            ``j * omega_rad_s``.
        """
        return 1j * omega_rad_s

    @property
    def nyquist_rad_s(self) -> float:
        """Nyquist frequency in rad/s (infinite for continuous time)."""
        return math.inf


@dataclass(frozen=True)
class Discrete:
    """Discrete time with sampling time ``ts_s`` in seconds (``z = exp(j*omega*ts_s)``).

    Parameters
    ----------
    ts_s : float
        Sampling time in seconds, finite and ``> 0``.

    Raises
    ------
    DataError
        If ``ts_s`` is not a finite positive number.
    """

    ts_s: float

    def __post_init__(self) -> None:
        if not (isinstance(self.ts_s, (int, float)) and math.isfinite(self.ts_s) and self.ts_s > 0):
            raise DataError(f"Discrete time base needs a finite sampling time ts_s > 0 s, got {self.ts_s!r}")

    def to_control_dt(self) -> float:
        """Return python-control's ``dt`` for this time base.

        Returns
        -------
        float
            The sampling time in s.
        """
        return float(self.ts_s)

    def point(self, omega_rad_s: float | complex) -> complex:
        """Return ``z = exp(j*omega*ts_s)`` for a frequency in rad/s.

        Parameters
        ----------
        omega_rad_s : float or complex
            Frequency in rad/s.

        Returns
        -------
        complex
            The z-plane point.
        """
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

    Parameters
    ----------
    sys : object
        Anything with python-control's ``dt`` attribute (missing: continuous).

    Returns
    -------
    Continuous or Discrete
        The time base.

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
    """Return True if two time bases are equal (sampling times equal to ``rtol``).

    Parameters
    ----------
    a, b : Continuous or Discrete
        Time bases.
    rtol : float
        Relative tolerance on the sampling times.

    Returns
    -------
    bool
        Both continuous, or both discrete with equal sampling times.
    """
    if isinstance(a, Continuous) and isinstance(b, Continuous):
        return True
    if isinstance(a, Discrete) and isinstance(b, Discrete):
        return math.isclose(a.ts_s, b.ts_s, rel_tol=rtol)
    return False
