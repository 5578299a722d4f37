"""Time-domain figures of a step of ``r_z`` (thesis Sec. 4.5, Fig. 3.6, 4.11, 5.4, 7.3-7.4).

The thesis judges its inferential controllers also by their step responses ("overshoot and
settling time are substantially improved", Sec. 4.5). :func:`step_metrics` turns one sampled
step response ``(t, z, u)`` into the numbers an engineer asks for before deploying a controller:

* ``final_ratio``: the final value of ``z`` over the step (1 for static tracking). The final
  value is the mean over the last ``final_fraction`` of the time after the step, so that the
  measurement noise of a run on the twin does not decide it;
* ``overshoot_pct``: ``(max z - step) / step * 100`` after the step (0 when ``z`` never
  passes the step; sign-aware for a negative step);
* ``settling_time_s``: 2 % settling time, the time after the step from which ``|z - step|``
  stays within ``band * |step|`` (``inf`` when the last sample is still outside: "never");
* ``rise_time_s``: 10 %-90 % rise time of ``z`` towards the step, with linear interpolation
  between samples (``inf`` when ``z`` never reaches 90 % of the step);
* ``peak_u``: the largest ``|u|`` over the record (A), the actuator's demand.

All figures are relative to the *reference* (the step), not to the response's own final
value: a loop that settles at half the step has ``settling_time_s = inf``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from inferctl.errors import DataError, ShapeError

__all__ = ["StepMetrics", "step_metrics", "step_metrics_dict"]


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures of ``z`` for a step of ``r_z`` (relative to the step).

    Attributes
    ----------
    final_ratio : float
        Final value of ``z`` divided by the step (mean over the last ``final_fraction`` of
        the record after the step).
    overshoot_pct : float
        ``100 (peak - step) / step`` (>= 0).
    settling_time_s : float
        2 % settling time after the step (s); ``inf`` if never settled within the record.
    rise_time_s : float
        10-90 % rise time (s); ``inf`` if 90 % is never reached.
    peak_u : float
        ``max |u|`` over the record (A); NaN when no ``u`` was given.
    step : float
        The step height (m).
    band : float
        The relative settling band (0.02).
    """

    final_ratio: float
    overshoot_pct: float
    settling_time_s: float
    rise_time_s: float
    peak_u: float
    step: float
    band: float = 0.02

    def tracks(self, rel_tol: float = 0.01) -> bool:
        """Whether the final value lies within ``rel_tol`` of the step (issue 17: 1 %).

        Parameters
        ----------
        rel_tol : float
            Relative tolerance on ``final_ratio - 1``.

        Returns
        -------
        bool
            ``|final_ratio - 1| <= rel_tol``.
        """
        return bool(abs(self.final_ratio - 1.0) <= rel_tol)


def _crossing_time(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """First time ``x`` reaches ``level`` (``x`` rising through it), linearly interpolated."""
    idx = np.nonzero(x >= level)[0]
    if idx.size == 0:
        return math.inf
    k = int(idx[0])
    if k == 0:
        return float(t[0])
    x0, x1 = float(x[k - 1]), float(x[k])
    frac = (level - x0) / (x1 - x0) if x1 != x0 else 0.0
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def step_metrics(t_s: ArrayLike, z: ArrayLike, u: ArrayLike | None = None, *, step: float,
                 t_step_s: float = 0.0, band: float = 0.02,
                 final_fraction: float = 0.1) -> StepMetrics:
    """Compute the step figures of a sampled response (see the module docstring).

    Parameters
    ----------
    t_s : array_like
        Sample times (s), increasing, 1-D.
    z : array_like
        Performance output (m), same shape.
    u : array_like, optional
        Plant input (A), same shape; its peak ``|u|`` is reported (NaN without it).
    step : float
        Step height (m), non-zero.
    t_step_s : float
        Time of the step (s); samples before it are ignored except for ``peak_u``.
    band : float
        Relative settling band (0.02: the 2 % settling time).
    final_fraction : float
        Fraction of the record after the step whose mean is the final value, in (0, 1].

    Returns
    -------
    StepMetrics
        The figures.

    Raises
    ------
    ShapeError
        If ``t_s``, ``z`` (and ``u``) are not equal 1-D arrays.
    DataError
        For a zero or non-finite step, a band or fraction out of range, a step after the
        end of the record, or non-finite samples.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 10001)
    >>> m = step_metrics(t, 1.0 - np.exp(-t), step=1.0)
    >>> round(m.settling_time_s, 2), round(m.rise_time_s, 2), m.overshoot_pct
    (3.91, 2.2, 0.0)
    """
    t = np.asarray(t_s, dtype=float)
    x = np.asarray(z, dtype=float)
    if t.ndim != 1 or t.shape != x.shape:
        raise ShapeError(f"t_s {t.shape} and z {x.shape} must be equal 1-D arrays")
    uu = None if u is None else np.asarray(u, dtype=float)
    if uu is not None and uu.shape != t.shape:
        raise ShapeError(f"u {uu.shape} must have the shape of t_s {t.shape}")
    step = float(step)
    if step == 0 or not math.isfinite(step):
        raise DataError(f"step must be a non-zero finite height, got {step}")
    if not 0 < band < 1:
        raise DataError(f"band must lie in (0, 1), got {band}")
    if not 0 < final_fraction <= 1:
        raise DataError(f"final_fraction must lie in (0, 1], got {final_fraction}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise DataError("the step response has non-finite samples (an unstable loop has no step metrics)")
    after = t >= t_step_s
    if np.count_nonzero(after) < 2:
        raise DataError(f"the step at {t_step_s} s leaves fewer than 2 samples before the end {t[-1]} s")
    ta, xa = t[after], x[after] / step  # normalized: target 1, rising
    t_from = float(ta[-1] - final_fraction * (ta[-1] - ta[0]))
    final = float(np.mean(xa[ta >= t_from]))
    over = max(0.0, float(np.max(xa) - 1.0) * 100.0)
    outside = np.abs(xa - 1.0) > band
    if outside[-1]:
        settle = math.inf
    elif not np.any(outside):
        settle = 0.0
    else:
        settle = float(ta[int(np.nonzero(outside)[0][-1]) + 1] - t_step_s)
    t10, t90 = _crossing_time(ta, xa, 0.1), _crossing_time(ta, xa, 0.9)
    rise = t90 - t10 if math.isfinite(t90) else math.inf
    peak_u = math.nan if uu is None or uu.size == 0 else float(np.max(np.abs(uu)))
    return StepMetrics(final, over, settle, rise, peak_u, step, band)


def step_metrics_dict(m: StepMetrics | None) -> dict[str, Any] | None:
    """JSON view of :class:`StepMetrics` (``None`` for an unstable loop), with ``tracks``.

    Parameters
    ----------
    m : StepMetrics or None
        The figures.

    Returns
    -------
    dict or None
        The fields and ``tracks`` (final value within 1 % of the step).
    """
    if m is None:
        return None
    return {**asdict(m), "tracks": m.tracks()}
