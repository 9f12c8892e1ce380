"""Zero-lag low-pass filtering and derivatives of sampled joint coordinates.

Measured coordinates (motion capture, joint angles from another tool) carry
noise that differentiation amplifies: the acceleration of a 1 mrad jitter at
100 Hz is 10 rad/s^2.  Paper 004 filters the coordinates with a 4th-order
Butterworth low-pass at 5 Hz without phase shift and differentiates by finite
differences; so does this module:

* :func:`lowpass` runs ``scipy.signal.butter`` (second-order sections, for
  numerical robustness) forwards and backwards (``sosfiltfilt``): zero phase
  lag, and the magnitude response squared, so the effective order is twice the
  design order and the -3 dB point sits slightly below the cut-off (the usual
  "filtfilt" convention, which the paper follows).  The ends are padded by odd
  reflection (scipy's default), so a motion that starts at rest keeps starting
  at rest.
* :func:`derivatives` takes second-order central differences of the filtered
  signal (``numpy.gradient``, second-order one-sided at the ends):
  qd = D q, qdd = D qd.  On a uniform grid the error is O(dt^2) times the third
  derivative; for a 5 Hz signal sampled at 100 Hz that is under 1 % of qdd.

A motion that already carries exact derivatives (a motionspec prediction:
spline derivatives in ``trajectory.csv``) is used as it is unless filtering is
asked for (``motion.source``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionspec.errors import MotionspecError


class SignalError(MotionspecError, ValueError):
    """A signal cannot be filtered or differentiated as asked (too short, not uniformly sampled, bad cut-off)."""


@dataclass(frozen=True)
class FilterOptions:
    """Butterworth low-pass (paper 004: 4th order, 5 Hz, zero lag); ``cutoff_hz=None`` switches it off."""

    cutoff_hz: float | None = 5.0
    order: int = 4

    def describe(self) -> str:
        if self.cutoff_hz is None:
            return "not filtered"
        return f"Butterworth low-pass, order {self.order}, {self.cutoff_hz:g} Hz, forwards and backwards (zero lag)"


UNIFORM_TOLERANCE = 1e-3  # largest relative deviation of a time step from the mean step


def sample_rate(time: np.ndarray) -> float:
    """Samples per second of a uniformly sampled time vector; ``SignalError`` if it is not uniform."""
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or len(time) < 3:
        raise SignalError(f"a motion needs at least 3 samples, got {len(time)}")
    dt = np.diff(time)
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0])
        raise SignalError(f"time does not increase at sample {k + 1} ({time[k]:g} s then {time[k + 1]:g} s)")
    mean = float(dt.mean())
    worst = float(np.max(np.abs(dt - mean)) / mean)
    if worst > UNIFORM_TOLERANCE:
        raise SignalError(f"the samples are not uniform in time (a step differs by {100 * worst:.2g} % from the "
                          f"mean {mean:g} s); filtering and finite differences need a constant rate: resample the "
                          "motion first")
    return 1.0 / mean


def lowpass(values: np.ndarray, rate_hz: float, options: FilterOptions) -> np.ndarray:
    """``values`` (signals along the last axis) filtered forwards and backwards (see the module docstring)."""
    from scipy.signal import butter, sosfiltfilt

    values = np.asarray(values, dtype=float)
    if options.cutoff_hz is None:
        return values.copy()
    nyquist = 0.5 * rate_hz
    if not 0.0 < options.cutoff_hz < nyquist:
        raise SignalError(f"the cut-off {options.cutoff_hz:g} Hz must lie between 0 and the Nyquist frequency "
                          f"{nyquist:g} Hz of the {rate_hz:g} Hz samples")
    if options.order < 1:
        raise SignalError(f"the filter order must be at least 1, got {options.order}")
    sos = butter(options.order, options.cutoff_hz / nyquist, btype="low", output="sos")
    pad = 3 * (2 * len(sos) + 1)  # scipy's default padding for sosfiltfilt
    if values.shape[-1] <= pad:
        raise SignalError(f"{values.shape[-1]} samples are too few to filter with order {options.order} "
                          f"(more than {pad} needed); lower the order or switch the filter off")
    return sosfiltfilt(sos, values, axis=-1)


def derivatives(q: np.ndarray, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(qd, qdd) by second-order central differences along the last axis (see the module docstring)."""
    time = np.asarray(time, dtype=float)
    qd = np.gradient(q, time, axis=-1, edge_order=2)
    qdd = np.gradient(qd, time, axis=-1, edge_order=2)
    return qd, qdd
