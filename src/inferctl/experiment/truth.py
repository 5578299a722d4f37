"""The ``Truth`` capability of a plant: what only a plant with a known linear dynamics has.

A plant either has a truth or not (``Plant.truth`` is a :class:`Truth` or ``None``).  The
digital twin has one: its exact FRF (thesis Fig. 2.3, the comparison the thesis never had), its
full linear model, its modes and a closed loop it can run with any controller.  A
:class:`~inferctl.experiment.protocol.RecordedPlant` (or a user's hardware, whose dynamics are
unknown) has none: every step of the method computes its model-based part on any plant and
grades on the truth only when there is one.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.lti.frd import FrequencyResponse

__all__ = ["Truth"]


@runtime_checkable
class Truth(Protocol):
    """The known dynamics of a plant (the twin's): exact FRF, linear model, modes, runs.

    Attributes
    ----------
    ts_s : float
        Sampling time (s).
    fs_hz : float
        Sampling frequency (Hz).
    kinds : tuple of str
        Kind of each mode.

    Methods
    -------
    frf(omega_rad_s)
        Exact FRF ``u -> [z, y]`` on a grid in rad/s.
    linear_model()
        Full discrete linear model ``u -> [z, y]``.
    linear_closed_loop(controller)
        Linear closed loop with a discrete controller (for stability, Def. 3.1).
    run_closed_loop(controller, r_z, r_y, r_u, *, seed)
        Run the loop with any controller (noise and nonlinearity included).
    modes_hz(), mode_shapes(x_m)
        Eigenfrequencies (Hz) and mode shapes at positions ``x_m`` (m).

    Examples
    --------
    >>> import numpy as np
    >>> from inferctl.plant import DigitalTwin
    >>> truth = DigitalTwin.build().truth      # a recorded plant's truth is None
    >>> isinstance(truth, Truth), truth.ts_s, truth.frf(2 * np.pi * np.array([10.0])).data.shape
    (True, 0.001, (1, 2, 1))
    """

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        ...

    @property
    def fs_hz(self) -> float:
        """Sampling frequency in Hz."""
        ...

    @property
    def kinds(self) -> tuple[str, ...]:
        """Kind of each mode (``"bracket"``, ``"translation"``, ``"rotation"``, ...)."""
        ...

    def frf(self, omega_rad_s: ArrayLike) -> FrequencyResponse:
        """Exact FRF ``u -> [z, y]`` at ``omega_rad_s`` (rad/s)."""
        ...

    def linear_model(self, *, f_max_hz: float | None = None) -> control.StateSpace:
        """Full discrete linear model ``u -> [z, y]`` (modes up to ``f_max_hz`` in Hz)."""
        ...

    def linear_closed_loop(self, controller: control.StateSpace) -> control.StateSpace:
        """Linear closed loop ``[r_z, r_y, r_u] -> [z, y, u]`` with a discrete controller."""
        ...

    def run_closed_loop(self, controller: control.StateSpace, r_z: ArrayLike | None = None,
                        r_y: ArrayLike | None = None, r_u: ArrayLike | None = None, *,
                        seed: int) -> Any:
        """Run the loop with ``controller``; return the record (``u``, ``y``, ``z``)."""
        ...

    def modes_hz(self) -> NDArray[np.float64]:
        """Eigenfrequencies in Hz."""
        ...

    def mode_shapes(self, x_m: ArrayLike) -> NDArray[np.float64]:
        """Mode shapes at the positions ``x_m`` (m), shape ``(n_modes, n_x)``."""
        ...
