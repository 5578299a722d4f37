"""Figure helpers: Bode magnitude/phase with confidence bands, time responses, bar/line plots.

Every helper takes plain arrays (frequencies in Hz) and returns a matplotlib ``Figure``;
the caller stores the same arrays in ``results.json``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

__all__ = ["Curve", "bode", "db", "lines", "magnitude_limits_db", "step_plot", "wrapped_phase_deg"]


@dataclass(frozen=True)
class Curve:
    """One line in a frequency-response plot.

    Attributes
    ----------
    label : str
        Legend entry.
    freqs_hz : ndarray
        Frequencies in Hz.
    response : ndarray
        Complex response.
    style : str
        Matplotlib format string.
    band : tuple of ndarray, optional
        ``(lower, upper)`` magnitude bounds (absolute values) drawn as a shaded band.
    """

    label: str
    freqs_hz: NDArray[np.float64]
    response: NDArray[np.complex128]
    style: str = "-"
    band: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None


def _no_color(style: str) -> str:
    """Format string without a leading ``C<n>`` colour (when the colour is passed separately)."""
    return re.sub(r"^C\d", "", style)


def db(x: ArrayLike) -> NDArray[np.float64]:
    """Magnitude in dB (floor at 1e-300 to avoid log of zero).

    Parameters
    ----------
    x : array_like
        Complex or real values.

    Returns
    -------
    ndarray
        ``20 log10 |x|``.
    """
    return 20 * np.log10(np.maximum(np.abs(np.asarray(x)), 1e-300))


def wrapped_phase_deg(x: ArrayLike) -> NDArray[np.float64]:
    """Phase in degrees wrapped to the window (-360, 0], NaN where it wraps (no vertical lines).

    A lightly damped beam's phase unwrapped over a decade of modes and a delay runs to -1000
    degrees and more, which hides the phase of each mode; wrapped to one turn it stays
    readable, and a NaN at each wrap breaks the line there instead of drawing a jump.

    Parameters
    ----------
    x : array_like
        Complex response.

    Returns
    -------
    ndarray
        Phase in degrees in (-360, 0], with NaN inserted where consecutive points wrap.

    Examples
    --------
    >>> wrapped_phase_deg(np.exp(1j * np.radians([-340.0, -350.0, -370.0]))).round(6).tolist()
    [-340.0, -350.0, nan, -10.0]
    """
    xs = np.asarray(x, dtype=complex)
    return _wrapped_xy(np.arange(xs.size, dtype=float), xs)[1]


def _wrapped_xy(f: NDArray[np.float64], x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Frequencies and wrapped phase, the frequencies duplicated at the NaN breaks."""
    ph = np.degrees(np.unwrap(np.angle(np.asarray(x, dtype=complex))))
    w = -np.mod(-ph, 360.0)  # (-360, 0]
    jumps = np.nonzero(np.abs(np.diff(w)) > 180.0)[0]
    if not jumps.size:
        return np.asarray(f, dtype=float), w
    return (np.insert(np.asarray(f, dtype=float), jumps + 1, np.nan),
            np.insert(w, jumps + 1, np.nan))


def magnitude_limits_db(responses: Sequence[ArrayLike], *, margin_db: float = 10.0,
                        max_span_db: float = 200.0) -> tuple[float, float]:
    """Magnitude axis limits (dB) from the data: its range plus a margin, at most ``max_span_db``.

    Confidence bands are clipped to these limits, so a lower bound at zero does not stretch
    the axis to -600 dB.

    Parameters
    ----------
    responses : sequence of array_like
        The plotted responses (complex or magnitudes).
    margin_db : float
        Added below and above.
    max_span_db : float
        Largest span; the top of the data is kept.

    Returns
    -------
    tuple of float
        ``(low, high)`` in dB.
    """
    vals = [db(r) for r in responses if np.size(r)]
    finite = np.concatenate([v[np.isfinite(v) & (v > -290)] for v in vals]) if vals else np.zeros(0)
    if finite.size == 0:
        return -100.0, 0.0
    hi = float(np.max(finite)) + margin_db
    lo = max(float(np.min(finite)) - margin_db, hi - max_span_db)
    return lo, hi


def bode(
    curves: Sequence[Curve],
    *,
    title: str = "",
    phase: bool = True,
    xlim_hz: tuple[float, float] | None = None,
    ylabel: str = "magnitude [dB]",
    marks_hz: Sequence[float] = (),
) -> Figure:
    """Bode diagram (magnitude in dB, phase in degrees wrapped to (-360, 0]) against Hz, log axis.

    The legend sits outside the axes (right of them), never on the curves.

    Parameters
    ----------
    curves : sequence of Curve
        The lines (frequencies in Hz, complex responses, optional magnitude bands).
    title : str
        Axes title.
    phase : bool
        Draw the phase below the magnitude.
    xlim_hz : tuple of float, optional
        Frequency limits (Hz).
    ylabel : str
        Magnitude axis label.
    marks_hz : sequence of float
        Frequencies (Hz) marked by vertical dotted lines.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = Figure(figsize=(8.0, 5.6 if phase else 3.6))
    axes = fig.subplots(2, 1, sharex=True) if phase else [fig.subplots(1, 1)]
    ax_m = axes[0]
    lo_db, hi_db = magnitude_limits_db([c.response for c in curves])
    for c in curves:
        (line,) = ax_m.semilogx(c.freqs_hz, db(c.response), c.style, label=c.label, lw=1.2)
        if c.band is not None:
            # a lower 3-sigma bound at zero is -inf dB: clip the band to the data's axis range
            ax_m.fill_between(
                c.freqs_hz, np.clip(db(c.band[0]), lo_db, hi_db), np.clip(db(c.band[1]), lo_db, hi_db),
                color=line.get_color(), alpha=0.25, lw=0,
            )
        if phase:
            fw, ph = _wrapped_xy(np.asarray(c.freqs_hz, dtype=float), c.response)
            axes[1].semilogx(fw, ph, _no_color(c.style), color=line.get_color(), lw=1.0)
    ax_m.set_ylim(lo_db, hi_db)
    for f in marks_hz:
        for ax in axes:
            ax.axvline(f, color="0.6", lw=0.7, ls=":")
    ax_m.set_ylabel(ylabel)
    ax_m.grid(True, which="both", alpha=0.3)
    if curves:
        ax_m.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax_m.set_title(title)
    if phase:
        axes[1].set_ylabel("phase [deg]")
        axes[1].set_ylim(-365.0, 5.0)
        axes[1].set_yticks([-360, -270, -180, -90, 0])
        axes[1].grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    if xlim_hz:
        ax_m.set_xlim(*xlim_hz)
    fig.tight_layout()
    return fig


def lines(
    series: Sequence[tuple[str, ArrayLike, ArrayLike, str]],
    *,
    xlabel: str,
    ylabel: str,
    title: str = "",
    logx: bool = False,
    logy: bool = False,
    markers: Sequence[tuple[ArrayLike, ArrayLike, str]] = (),
    size: tuple[float, float] = (8.0, 3.6),
) -> Figure:
    """Draw a line plot.

    Parameters
    ----------
    series : sequence of tuple
        ``(label, x, y, style)`` per line.
    xlabel, ylabel, title : str
        Axis labels and title.
    logx, logy : bool
        Logarithmic axes.
    markers : sequence of tuple
        ``(x, y, label)`` drawn as circles.
    size : tuple of float
        Figure size (inches).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = Figure(figsize=size)
    ax = fig.subplots(1, 1)
    for label, x, y, style in series:
        ax.plot(x, y, style, label=label, lw=1.2)
    for x, y, label in markers:
        ax.plot(x, y, "o", mfc="none", label=label)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if series or markers:  # outside the axes: never on the data
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def step_plot(
    t_s: ArrayLike,
    responses: dict[str, tuple[ArrayLike, ArrayLike]],
    *,
    reference: ArrayLike | None = None,
    title: str = "",
    styles: dict[str, str] | None = None,
    overlay: dict[str, tuple[ArrayLike, ArrayLike]] | None = None,
    overlay_label: str = "twin",
) -> Figure:
    """Step responses of ``z`` (top) and ``y`` (bottom) in mm for several controllers.

    Parameters
    ----------
    t_s : array_like
        Time (s).
    responses : dict
        ``{name: (z, y)}`` in metres.
    reference : array_like, optional
        The reference, drawn dashed.
    title : str
        Figure title.
    styles : dict, optional
        Matplotlib format string per name.
    overlay : dict, optional
        Same layout as ``responses``, drawn dotted (e.g. the twin's measured responses over
        the model's simulated ones).
    overlay_label : str
        Legend suffix of the overlay.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = Figure(figsize=(8.0, 5.6))
    ax_z, ax_y = fig.subplots(2, 1, sharex=True)
    t = np.asarray(t_s)
    for name, (z, y) in responses.items():
        st = (styles or {}).get(name, "-")
        (lz,) = ax_z.plot(t, 1e3 * np.asarray(z), st, lw=1.3, label=f"{name}")
        ax_y.plot(t, 1e3 * np.asarray(y), _no_color(st), lw=1.3, color=lz.get_color())
        if overlay and name in overlay:
            zo, yo = overlay[name]
            ax_z.plot(t, 1e3 * np.asarray(zo), ":", lw=1.0, color=lz.get_color(),
                      label=f"{name} ({overlay_label})")
            ax_y.plot(t, 1e3 * np.asarray(yo), ":", lw=1.0, color=lz.get_color())
    if reference is not None:
        for ax in (ax_z, ax_y):
            ax.plot(t, 1e3 * np.asarray(reference), "k--", lw=0.7, label="r_z")
    ax_z.set_ylabel("z [mm]")
    ax_y.set_ylabel("y [mm]")
    ax_y.set_xlabel("time [s]")
    for ax in (ax_z, ax_y):
        ax.grid(True, alpha=0.3)
    ax_z.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax_z.set_title(title)
    fig.tight_layout()
    return fig
