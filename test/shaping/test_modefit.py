"""The free-swing fit (shaping/modefit.py) on synthetic records with known parameters."""

import math

import numpy as np
import pytest

from vib_smoother_ros.shaping.modefit import fit_free_swing, fitted


def record(f_hz, zeta, *, decay=0.0, lam=0.0, noise=0.005, seconds=30.0, rate=50.0, seed=3):
    """A damped sinusoid (0.08 rad) plus a constant, a real decay d e^(-lam t) and white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    wn = 2 * math.pi * f_hz
    wd = wn * math.sqrt(1 - zeta * zeta)
    y = 0.08 * np.exp(-zeta * wn * t) * np.cos(wd * t + 0.4) + 0.01 + decay * np.exp(-lam * t)
    return t, y + rng.normal(0.0, noise, t.size)


@pytest.mark.parametrize(('f_hz', 'zeta', 'lam'), [(0.147, 0.056, 0.40), (0.559, 0.039, 1.2)])
def test_a_slow_decay_in_the_record_does_not_bend_the_mode(f_hz, zeta, lam):
    """A vehicle's velocity loop settling after a stop adds d e^(-lam t) to the swing (the
    helicopter's and the quadrotor container's records): the fit recovers the mode's frequency
    within 0.3 % and its damping within 0.002, and reports the decay."""
    t, y = record(f_hz, zeta, decay=0.04, lam=lam)
    fit = fit_free_swing(t, y)
    assert fit is not None
    assert fit['frequency_hz'] == pytest.approx(f_hz, rel=3e-3)
    assert abs(fit['damping_ratio'] - zeta) <= 0.002
    assert fit['decay_per_s'] == pytest.approx(lam, rel=0.1)
    assert np.std(fitted(t, y, fit) - y) == pytest.approx(0.005, rel=0.1)  # only the noise left


def test_no_decay_is_reported_where_there_is_none():
    t, y = record(0.2, 0.01)
    fit = fit_free_swing(t, y)
    assert fit is not None
    assert 'decay_per_s' not in fit
    assert fit['frequency_hz'] == pytest.approx(0.2, rel=1e-3)


@pytest.mark.parametrize('amplitude', [1.0, 1e-6, 1e-10])
def test_the_fit_does_not_depend_on_the_swings_scale(amplitude):
    """Review finding: on the 2e-10 rad a shaper left after a replay, identify reported damping
    0.0100 for an undamped plant: the solver's absolute tolerances stopped it at its first guess.
    The same record at any scale gives the same frequency and damping."""
    t, y = record(0.2229, 0.0005, noise=0.0)
    fit = fit_free_swing(t, 0.3 + amplitude * y)
    assert fit is not None
    assert fit['damping_ratio'] == pytest.approx(0.0005, abs=2e-5)
    assert fit['frequency_hz'] == pytest.approx(0.2229, rel=1e-5)
    assert fit['amplitude'] == pytest.approx(0.08 * amplitude, rel=1e-3)
