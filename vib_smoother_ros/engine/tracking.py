r"""Live estimate of the swing frequency from a swing-angle stream (``tuning: measured``).

The estimator watches the swing while the drive command holds still (at rest, or in steady
travel): the swing is then free, a damped oscillation about a constant.  The stream is averaged
over blocks of about a sixteenth of the expected period (the same box filter on every sample keeps
the mode and averages the sensor noise down), and once the steady stretch spans
``MIN_PERIODS`` periods of the mode it finds, the window -- at most ``WINDOW_PERIODS`` periods,
the most recent -- is fitted with a damped sinusoid plus a constant by variable projection
(:mod:`vib_smoother_ros.shaping.modefit`, docs/theory.md 5.6 and 7), a few times a period.

An estimate is accepted when the swing's amplitude is at least ``MIN_AMPLITUDE_RAD`` and
``MIN_SNR`` standard errors, and the frequency's standard deviation is below
``MAX_REL_UNCERTAINTY`` of it; the last accepted estimate stays in force until a better window
replaces it.  A command change starts a new window; the estimate is kept.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Final

import numpy as np

from vib_smoother_ros.shaping.modefit import fit_free_swing
from vib_smoother_ros.types import NS_PER_S

MIN_AMPLITUDE_RAD: Final = 2e-3
MAX_SWING_RAD: Final = math.pi  # a sample beyond is no swing angle (a corrupt reading): skipped
MAX_REL_UNCERTAINTY: Final = 0.01
SAMPLES_PER_PERIOD: Final = 16  # block means per expected period
WINDOW_PERIODS: Final = 6.0  # the fitted window: the most recent periods of steady command
FITS_PER_PERIOD: Final = 4
COMMAND_STEADY: Final = 1e-9  # a change of the command larger than this ends a window


class FrequencyTracker:
    """Free-swing fits over a sliding window of the swing stream (module docstring).

    Parameters
    ----------
    rate_hz : float
        Nominal sample rate of the swing stream [Hz] (the actual spacing is measured).
    prior_hz : float
        Frequency expected before the first estimate, which sets the block length [Hz].
    """

    def __init__(self, rate_hz: float, prior_hz: float = 0.3) -> None:
        self.rate_hz = rate_hz
        self.prior_hz = prior_hz
        self.reset()

    def reset(self) -> None:
        """Forget everything learnt."""
        self._dt = 1.0 / self.rate_hz
        self._every = self._block_length(self.prior_hz)
        self._points: deque[tuple[float, float]] = deque()
        self._sum = [0.0, 0.0, 0]  # time, angle, samples of the open block
        self._command: float | None = None
        self._last_ns: int | None = None
        self._since_fit = 0
        self.frequency_hz: float | None = None
        self.damping_ratio = 0.0
        self.uncertainty_hz = math.inf
        self._accepted: float | None = None

    def _block_length(self, frequency_hz: float) -> int:
        return max(1, round(1.0 / (frequency_hz * self._dt * SAMPLES_PER_PERIOD)))

    def update(self, stamp_ns: int, angle_rad: float, command: float = 0.0) -> float | None:
        """Add one sample (swing angle [rad], commanded velocity [m/s]); returns the accepted
        frequency estimate [Hz] or None while there is not enough evidence."""
        if not abs(angle_rad) <= MAX_SWING_RAD or not math.isfinite(command):
            return self._accepted  # NaN, or no pendulum's swing (a corrupt sample)
        t = stamp_ns / NS_PER_S
        if self._last_ns is not None:
            gap = (stamp_ns - self._last_ns) / NS_PER_S
            if gap <= 0.0:
                return self._accepted
            if gap > 10.0 * self._dt:  # a hole in the stream: a new window
                self._new_window()
            else:
                self._dt += 0.01 * (gap - self._dt)
        self._last_ns = stamp_ns
        if self._command is None or abs(command - self._command) > COMMAND_STEADY:
            self._command = command
            self._new_window()
        s = self._sum
        s[0] += t
        s[1] += angle_rad
        s[2] += 1
        if s[2] >= self._every:
            self._points.append((s[0] / s[2], s[1] / s[2]))
            self._sum = [0.0, 0.0, 0]
            self._since_fit += 1
            period = 1.0 / (self.frequency_hz or self.prior_hz)
            while self._points and self._points[-1][0] - self._points[0][0] > (
                    WINDOW_PERIODS * period):
                self._points.popleft()
            if self._since_fit >= SAMPLES_PER_PERIOD // FITS_PER_PERIOD:
                self._since_fit = 0
                self._fit()
        return self._accepted

    def _new_window(self) -> None:
        self._points.clear()
        self._sum = [0.0, 0.0, 0]
        self._since_fit = 0

    def _fit(self) -> None:
        if len(self._points) < 8:
            return
        arr = np.array(self._points)
        fit = fit_free_swing(arr[:, 0], arr[:, 1])
        if fit is None or fit['amplitude'] < MIN_AMPLITUDE_RAD:
            return
        f, sd = fit['frequency_hz'], fit['frequency_sd_hz']
        self.frequency_hz, self.damping_ratio, self.uncertainty_hz = (
            f, fit['damping_ratio'], sd)
        if sd < MAX_REL_UNCERTAINTY * f:
            self._accepted = f
            every = self._block_length(f)
            if every > 1.5 * self._every or 1.5 * every < self._every:
                self._every = every  # the mode is far from the prior: re-block from here on
                self._new_window()

    def accepted(self) -> float | None:
        """The last trustworthy estimate [Hz] (module docstring), else None."""
        return self._accepted

    def report(self) -> dict[str, str]:
        """Diagnostic values: the estimate, its uncertainty, damping and acceptance."""
        f = self.frequency_hz
        return {'measured_frequency_hz': 'nan' if f is None else f'{f:.6g}',
                'measured_uncertainty_hz': f'{self.uncertainty_hz:.3g}',
                'measured_damping_ratio': f'{self.damping_ratio:.4g}',
                'measured_accepted': 'true' if self._accepted is not None else 'false'}
