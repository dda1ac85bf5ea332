"""The discretiser: unit sum, non-negative taps, exact zeros at the sampled pole, 20+ samples/period."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from vib_smoother_ros.shaping import designs as d
from vib_smoother_ros.shaping.discretize import discretize_impulses, fir_taps, taps_delay_s
from vib_smoother_ros.shaping.kernels import (
    Impulses,
    Kernel,
    discrete_residual_vibration,
    residual_vibration,
)

NAMES = [s.name for s in d.SHAPERS if s.name != 'none']
VTOL = {s.name for s in d.SHAPERS if s.at_design == 'vtol'} | {'two-hump-ei'}

designs = st.sampled_from(NAMES)
frequencies = st.floats(0.05, 10.0)
dampings = st.floats(0.0, 0.12)
samples_per_period = st.floats(20.0, 400.0)


def discrete_v(kernel, rate):
    taps = fir_taps(kernel, rate)
    return taps, float(discrete_residual_vibration(
        taps, rate_hz=rate, frequency_hz=kernel.frequency_hz, damping_ratio=kernel.damping_ratio))


@given(designs, frequencies, dampings, samples_per_period)
def test_taps_sum_to_one_and_are_non_negative(name, f, z, spp):
    """Sum h = 1 to the last bit; every design here has non-negative amplitudes, so h >= 0."""
    taps = fir_taps(d.design(name, frequency_hz=f, damping_ratio=z), spp * f)
    assert abs(math.fsum(taps) - 1.0) <= 2e-16
    assert taps.min() >= 0.0


@given(designs, frequencies, dampings, samples_per_period)
def test_discrete_residual_at_design_point(name, f, z, spp):
    """Discrete V at the design point <= 0.1 % (Vtol + 0.1 % for EI-type) from 20 samples/period."""
    kernel = d.design(name, frequency_hz=f, damping_ratio=z)
    _, v = discrete_v(kernel, spp * f)
    v_design = float(residual_vibration(kernel, frequency_hz=f, damping_ratio=z))
    bound = (v_design if name in VTOL else 0.0) + 1e-3
    assert v <= bound


@pytest.mark.parametrize('name', ['zv', 'zvd', 'one-piece', 'two-piece', 'four-piece'])
def test_zero_placed_exactly_at_twenty_samples_per_period(name):
    """Not just below 0.1 %: the zero sits on the sampled pole to rounding, at 20.37 samples/period."""
    kernel = d.design(name, frequency_hz=5.0, damping_ratio=0.02)
    _, v = discrete_v(kernel, 5.0 * 20.37)
    assert v < 1e-12


def test_linear_split_is_worse_than_exact_placement():
    """Negative control: a linear split of ZV at 20.5 samples/period leaves ~0.5 % residual."""
    kernel = d.zv(frequency_hz=1.0)
    rate = 20.5
    imp = kernel.factors[0]
    lin = Impulses(imp.times_s, imp.amplitudes, 0j)  # no pole: the discretiser splits linearly
    taps = discretize_impulses(lin, rate).taps
    v_lin = float(discrete_residual_vibration(taps, rate_hz=rate, frequency_hz=1.0))
    assert 0.002 < v_lin < 0.01
    assert discrete_v(kernel, rate)[1] < 1e-12


@given(st.sampled_from(['one-piece', 'two-piece', 'three-piece', 'zvd']), frequencies,
       samples_per_period)
def test_taps_converge_to_the_continuous_kernel(name, f, spp):
    """The taps' centroid matches the continuous delay within one sample, and V curves agree."""
    kernel = d.design(name, frequency_hz=f)
    rate = spp * f
    taps = fir_taps(kernel, rate)
    assert abs(taps_delay_s(taps, rate) - kernel.delay_s) <= 1.0 / rate
    r = np.array([0.5, 0.8, 1.2, 1.5])
    vc = residual_vibration(kernel, frequency_hz=r * f)
    vd = discrete_residual_vibration(taps, rate_hz=rate, frequency_hz=r * f)
    assert_allclose(vd, vc, atol=0.03 * 20 / spp + 1e-3)


def test_whole_sample_box_is_the_bin_integral():
    """A box of exactly N samples gives taps [1/2, 1, ..., 1, 1/2]/N: exact bin integrals."""
    taps = fir_taps(d.one_piece(frequency_hz=1.0), 10.0)
    assert_allclose(taps, np.r_[0.5, np.ones(9), 0.5] / 10.0, rtol=1e-14)


def test_identity_is_one_tap():
    """'none' is an explicit identity, not frequency 0."""
    assert_allclose(fir_taps(d.identity(), 100.0), [1.0])


def test_two_mode_kernel_keeps_both_discrete_zeros():
    """Factor-wise discretisation keeps the zero of each mode at its own sampled pole."""
    k = Kernel('two-mode', d.zv(frequency_hz=2.0).factors + d.zv(frequency_hz=5.3).factors, 2.0)
    taps = fir_taps(k, 117.0)
    for f in (2.0, 5.3):
        assert float(discrete_residual_vibration(taps, rate_hz=117.0, frequency_hz=f)) < 1e-12


def test_long_kernels_are_convolved_by_fft_to_the_direct_taps(monkeypatch):
    """Review finding: design four-piece at 0.01 Hz and 10 kHz took 351 s (direct convolution
    of 10^6-tap boxes).  Above DIRECT_PRODUCTS the factors go by FFT: the same taps as the
    direct product to 1e-14 of the largest, summing exactly to one."""
    from vib_smoother_ros.shaping import discretize

    fft_convolve = discretize.fft_convolve

    kernel = d.design('four-piece', frequency_hz=0.05)
    direct = fir_taps(kernel, 1000.0)
    calls = []
    monkeypatch.setattr(discretize, 'DIRECT_PRODUCTS', 0)
    monkeypatch.setattr(discretize, 'fft_convolve',
                        lambda a, b: calls.append(b.size) or fft_convolve(a, b))
    fast = fir_taps(kernel, 1000.0)
    assert calls  # the long kernel went by FFT
    assert fast.size == direct.size == 40001
    assert np.abs(fast - direct).max() <= 1e-14 * direct.max()
    assert math.fsum(fast) == 1.0


def test_taps_by_fft_are_never_negative():
    """Review finding: a 0.01 Hz ZVD at 1 kHz (by FFT) had 3020 taps at about -3e-17, where
    docs/theory.md 1.1 says h >= 0: the transforms' rounding where the product is zero.  Taps
    of non-negative factors stay non-negative, and still sum to one exactly."""
    for kernel in (d.design('zvd', frequency_hz=0.01), d.design('two-piece', frequency_hz=0.01)):
        taps = fir_taps(kernel, 1000.0)
        assert taps.min() >= 0.0
        assert math.fsum(taps) == 1.0
