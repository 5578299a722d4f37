r"""The excitation's per-line gain when another controller is put in the loop (issue 21).

The experiments excite ``r_u`` in the loop ``u = -K y + r_u``, so the plant input at a line is
``u = S r_u`` with the input sensitivity ``S = 1 / (1 + Gy K)`` and the outputs are
``y = Gy S r_u``, ``z = Gz S r_u``.  With a tight loop (an iteration's step, Sec. 4.1) ``|S|``
is 10-25 times smaller below the bandwidth than with ``K_exp`` (on the twin: 0.004-0.014 at
0.5-4 Hz against 0.07-0.2), so the same ``r_u`` puts 20-28 dB less signal into the plant and
its outputs in the band the inferential criterion needs; the step-1 model of the iteration was
off by 18-88 % there (docs/iterate.md).

The gain keeps the plant input's spectrum of the previous step:

.. math::

    a_k(f) = a_{k-1}(f) \, \frac{|S_{k-1}(f)|}{|S_k(f)|}
           = a_{k-1}(f) \, \frac{|1 + G_y(f) K_k(f)|}{|1 + G_y(f) K_{k-1}(f)|},

with ``Gy`` the FRF measured at the previous step (``a_0 = 1``: step 0's ``r_u``), clipped
to ``[GAIN_MIN, GAIN_MAX]``.  Then ``|u_k| = |S_k| a_k |r_u| = |u_{k-1}|``: the actuator sees
the spectrum it saw with ``K_exp``, and the outputs keep their signal-to-noise ratio (the
noise part of ``y`` is ``S v``, smaller with the tighter loop).  The FRFs are ratios to the
known excitation, so the gain changes only their variance, never their expectation.

Frequencies in Hz (the gain is a function of the line frequency).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.experiment.multisine import Multisine

__all__ = ["GAIN_MAX", "GAIN_MIN", "ExcitationGain", "input_preserving_gain"]

FArray = NDArray[np.float64]

#: Largest and smallest gain of a line (a bounded excitation whatever the model says).
GAIN_MAX = 100.0
GAIN_MIN = 0.1


@dataclass(frozen=True, eq=False)
class ExcitationGain:
    """Amplitude factor per line frequency for every experiment's ``r_u``.

    Attributes
    ----------
    freqs_hz : ndarray
        Frequencies (Hz), strictly ascending.
    gain : ndarray
        Factor ``> 0`` at each; between them ``log(gain)`` is interpolated linearly in
        frequency, outside the end values hold.
    """

    freqs_hz: FArray
    gain: FArray

    def __post_init__(self) -> None:
        f = np.asarray(self.freqs_hz, dtype=float)
        g = np.asarray(self.gain, dtype=float)
        if f.ndim != 1 or f.size < 1 or f.shape != g.shape:
            raise DataError("an excitation gain needs one factor per frequency (1-D, same size)")
        if not (np.all(np.isfinite(f)) and np.all(np.diff(f) > 0)):
            raise DataError("the excitation gain's frequencies (Hz) must be finite and ascending")
        if not (np.all(np.isfinite(g)) and np.all(g > 0)):
            raise DataError("the excitation gain's factors must be finite and > 0")
        object.__setattr__(self, "freqs_hz", f)
        object.__setattr__(self, "gain", g)

    def at(self, freqs_hz: ArrayLike) -> FArray:
        """Return the factor at ``freqs_hz`` (Hz): log-linear interpolation, ends held."""
        f = np.asarray(freqs_hz, dtype=float)
        return np.exp(np.interp(f, self.freqs_hz, np.log(self.gain)))

    def apply(self, ms: Multisine) -> Multisine:
        """Return ``ms`` with each line's amplitude multiplied by the factor at its frequency."""
        return Multisine(ms.ts_s, ms.period_samples, ms.harmonics,
                         ms.amplitudes * self.at(ms.freqs_hz), ms.phases)

    def to_json(self) -> dict[str, list[float]]:
        """Return ``{"freqs_hz": [...], "gain": [...]}`` (full precision)."""
        return {"freqs_hz": [float(x) for x in self.freqs_hz],
                "gain": [float(x) for x in self.gain]}

    @classmethod
    def from_json(cls, data: Any, where: str) -> ExcitationGain:
        """Rebuild from :meth:`to_json`; ``where`` names the file for the error."""
        if not (isinstance(data, dict) and isinstance(data.get("freqs_hz"), list)
                and isinstance(data.get("gain"), list)):
            raise DataError(f"{where}: excitation_gain must be {{'freqs_hz': [...], 'gain': [...]}}"
                            "; make the plan again")
        return cls(np.asarray(data["freqs_hz"], dtype=float), np.asarray(data["gain"], dtype=float))


def input_preserving_gain(freqs_hz: ArrayLike, gy: ArrayLike, k_prev: ArrayLike,
                          k_new: ArrayLike, previous: ExcitationGain | None = None
                          ) -> ExcitationGain:
    """Return ``a_k = a_{k-1} |1 + Gy K_new| / |1 + Gy K_prev|``, clipped (module docstring).

    Parameters
    ----------
    freqs_hz : array_like, shape (F,)
        The lines where ``Gy`` was measured (Hz), ascending.
    gy : array_like of complex, shape (F,)
        The plant's FRF ``y / u`` measured at the previous step.
    k_prev, k_new : array_like of complex, shape (F,)
        The previous and the new loop controller ``e_y -> u`` at those lines.
    previous : ExcitationGain, optional
        ``a_{k-1}`` (default 1).

    Returns
    -------
    ExcitationGain
        On ``freqs_hz``, in ``[GAIN_MIN, GAIN_MAX]``.

    Raises
    ------
    DataError
        For shapes that differ or values that are not finite.

    Examples
    --------
    >>> g = input_preserving_gain([1.0, 2.0], [1.0, 1.0], [1.0, 1.0], [9.0, 3.0])
    >>> [round(float(x), 6) for x in g.gain]   # |1 + 9| / |1 + 1|, |1 + 3| / |1 + 1|
    [5.0, 2.0]
    """
    f = np.asarray(freqs_hz, dtype=float)
    arrs = [np.asarray(x, dtype=complex) for x in (gy, k_prev, k_new)]
    if any(a.shape != f.shape for a in arrs) or f.ndim != 1:
        raise DataError("input_preserving_gain needs Gy and both controllers on the lines (1-D, "
                        "same size)")
    g, kp, kn = arrs
    if not all(np.all(np.isfinite(a)) for a in arrs):
        raise DataError("input_preserving_gain: Gy or a controller is not finite on the lines")
    prev = np.ones(f.size) if previous is None else previous.at(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(1.0 + g * kn) / np.abs(1.0 + g * kp)
    ratio = np.where(np.isfinite(ratio), ratio, GAIN_MAX)
    return ExcitationGain(f, np.clip(prev * ratio, GAIN_MIN, GAIN_MAX))
