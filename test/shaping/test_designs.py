"""Every shaper and smoother against the numbers Huang (2023) and Klipper state, and closed forms.

The shaper lists come from the registry (``designs.SHAPERS``); the oracles are typed in from their
sources (``reference_fits.py``, the book's printed values) or are closed forms written here.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from test.shaping import reference_fits as ref
from vib_smoother_ros.shaping import designs as d
from vib_smoother_ros.shaping.analysis import damping_curve, insensitivity_band
from vib_smoother_ros.shaping.kernels import ShaperDesignError, convolve, residual_vibration

ALL = [s.name for s in d.SHAPERS if s.name != 'none']
ZERO_AT_DESIGN = [s.name for s in d.SHAPERS if s.at_design == 'zero']
VTOL_AT_DESIGN = [s.name for s in d.SHAPERS if s.at_design == 'vtol']
EI_FAMILY = ['ei', 'two-hump-ei', 'three-hump-ei']
DAMPINGS = [0.0, 0.05, 0.1, 0.2]


def max_damping(name):
    """Damping limit of a design (the EI family's are Klipper's)."""
    return ref.KLIPPER_MAX_DAMPING.get(name, 0.95)


def v_at(kernel, ratio, damping=None):
    z = kernel.damping_ratio if damping is None else damping
    return float(residual_vibration(kernel, frequency_hz=ratio * kernel.frequency_hz,
                                    damping_ratio=z))


# Book, section 2.5: 5 % insensitivity bands, checked to one unit of the printed last digit.
@pytest.mark.parametrize(('name', 'derivatives', 'lo', 'hi', 'unit'), [
    ('one-piece', 1, 0.953, 1.052, 1e-3),
    ('two-piece', 1, 0.81, None, 1e-2),
    ('two-piece', 2, 0.70, None, 1e-2),
    ('two-piece', 3, 0.63, None, 1e-2),
    ('three-piece', 1, 0.747, None, 1e-3),
])
def test_book_insensitivity_bands(name, derivatives, lo, hi, unit):
    """The bands of Figs. 2.4-2.9 reproduce within the book's printed precision."""
    k = d.design(name, frequency_hz=0.7, derivatives=derivatives)
    band = insensitivity_band(k)
    assert abs(band.lo - lo) <= unit
    if hi is None:
        assert band.hi is None
    else:
        assert abs(band.hi - hi) <= unit


def test_s3d_lower_edge_is_0_6233():
    """The book's 0.63 for s3D is 0.6233 (docs/theory.md 3.2): pin the exact value."""
    band = insensitivity_band(d.two_piece(frequency_hz=1.0, derivatives=3))
    assert_allclose(band.lo, 0.6233, atol=5e-5)


def test_three_piece_multipliers_match_book_reciprocal_reading():
    """Book r = 0.7545, p = 1.2277 are 1/P and 1/R of the solved zero multipliers (erratum)."""
    p_mult, r_mult = d.three_piece_multipliers(0.05, 0.0)
    assert_allclose(1.0 / p_mult, 0.7545, atol=5e-5)
    assert_allclose(1.0 / r_mult, 1.2277, atol=5e-5)
    k = d.three_piece(frequency_hz=1.0)
    assert_allclose(k.duration_s, 1.9822, atol=5e-5)


def test_three_piece_literal_reading_fails_the_books_numbers():
    """Negative check: boxes T1/p, T1/r with the printed p, r give 4.41 % at design, not 5 %."""
    from vib_smoother_ros.shaping.kernels import Box, Kernel
    literal = Kernel('literal', (Box(1 / 1.2277), Box(1 / 0.7545)), 1.0)
    assert_allclose(v_at(literal, 1.0), 0.0441, atol=5e-4)


@pytest.mark.parametrize(('z', 'p', 'r'), [(0.02, 1.3651, 0.8075), (0.05, 1.4399, 0.7972),
                                           (0.1, 1.6259, 0.7810)])
def test_three_piece_damped_solutions(z, p, r):
    """Damped three-piece designs (docs/theory.md 3.3) reproduce the table's values to its precision."""
    assert_allclose(d.three_piece_multipliers(0.05, z), (p, r), atol=5e-5)


@pytest.mark.parametrize(('vtol', 'p', 'r'), [(0.005, 1.07666, 0.93368), (0.01, 1.11294, 0.90842),
                                              (0.02, 1.17101, 0.87465), (0.1, 1.64321, 0.75923)])
def test_three_piece_vtol_sweep(vtol, p, r):
    """Undamped three-piece multipliers over Vtol (docs/theory.md 3.3, table)."""
    assert_allclose(d.three_piece_multipliers(vtol, 0.0), (p, r), atol=5e-5)


@pytest.mark.parametrize('name', [n for n in ZERO_AT_DESIGN if n != 'two-hump-ei'])
@pytest.mark.parametrize('z', DAMPINGS)
def test_zero_vibration_at_design(name, z):
    """V = 0 at the design point (continuous, < 1e-9) for the zero-vibration designs, any damping."""
    assert v_at(d.design(name, frequency_hz=1.3, damping_ratio=z), 1.0) < 1e-9


def test_two_hump_ei_is_zero_at_design_undamped():
    """Two-hump EI has a zero between its humps at the design frequency (undamped)."""
    assert v_at(d.design('two-hump-ei', frequency_hz=1.3, v_tol=0.1), 1.0) < 1e-12


@pytest.mark.parametrize('name', ['three-piece', 'ei', 'three-hump-ei', 'mei'])
def test_vtol_at_design_undamped(name):
    """Undamped, the Vtol-type closed forms touch exactly Vtol at the design point, with zero
    slope (three-hump EI at 10 %, where no 5 % fit replaces its closed form)."""
    vtol = 0.1 if name == 'three-hump-ei' else 0.05
    k = d.design(name, frequency_hz=0.9, v_tol=vtol)
    assert_allclose(v_at(k, 1.0), vtol, atol=1e-9)
    h = 1e-5
    assert abs(v_at(k, 1 + h) - v_at(k, 1 - h)) / (2 * h) < 1e-4


@pytest.mark.parametrize('z', [0.05, 0.1])
def test_three_piece_vtol_at_design_damped(z):
    """The damped three-piece keeps V = Vtol with zero slope at its design point."""
    k = d.design('three-piece', frequency_hz=0.9, damping_ratio=z)
    assert_allclose(v_at(k, 1.0), 0.05, atol=1e-9)
    h = 1e-5
    assert abs(v_at(k, 1 + h) - v_at(k, 1 - h)) / (2 * h) < 1e-4


@pytest.mark.parametrize('name', EI_FAMILY)
@pytest.mark.parametrize('z', [0.0, 0.02, 0.05, 0.1, 0.15, 0.2])
def test_ei_family_at_least_as_insensitive_as_klippers_fits(name, z):
    """Over the 5 % band of Klipper's curve fit, the design's peak V is at most the fit's own
    peak there (the fits overshoot 5 % by up to 0.6 points): never less insensitive."""
    if z > max_damping(name):
        pytest.skip('beyond the damping the shaper accepts')
    amps, times = ref.klipper_fit(name, z)
    lo, hi, fit_peak = ref.band(amps, times, z)
    k = d.design(name, frequency_hz=1.0, damping_ratio=z)
    r = np.linspace(lo, hi, 8001)
    ours = float(residual_vibration(k, frequency_hz=r, damping_ratio=z).max())
    assert ours <= max(fit_peak, 0.05) + 1e-6


@pytest.mark.parametrize('z', [0.02, 0.05, 0.1, 0.2])
def test_ei_at_least_as_insensitive_as_the_books_fit(z):
    """Against the book's printed EI fit (2.49-2.51) likewise: never less insensitive."""
    amps, times = ref.book_ei_fit(z)
    lo, hi, fit_peak = ref.band(amps, times, z)
    k = d.design('ei', frequency_hz=1.0, damping_ratio=z)
    r = np.linspace(lo, hi, 8001)
    assert float(residual_vibration(k, frequency_hz=r, damping_ratio=z).max()) <= max(
        fit_peak, 0.05) + 1e-6


def test_old_multi_hump_rule_fails_the_fits_band():
    """Negative control: the undamped closed form with damping only through K (the old rule)
    exceeds 9 % inside the three-hump fit's band at zeta = 0.1, so the test above can fail."""
    z, v = 0.1, 0.05
    k_ = np.exp(-z * np.pi / np.sqrt(1 - z * z))
    a1 = (1 + 3 * v + 2 * np.sqrt(2 * v * (v + 1))) / 16
    a2 = (1 - v) * k_ / 4
    amps = np.array([a1, a2, ((1 + v) / 2 - 2 * a1) * k_ ** 2, a2 * k_ ** 2, a1 * k_ ** 4])
    times = np.arange(5) * 0.5 / np.sqrt(1 - z * z)
    lo, hi, _ = ref.band(*ref.klipper_fit('three-hump-ei', z), z)
    assert ref.vibration(amps / amps.sum(), times, z, np.linspace(lo, hi, 4001)).max() > 0.09


@pytest.mark.parametrize('name', EI_FAMILY)
def test_ei_family_refuses_damping_beyond_its_limit(name):
    """Above Klipper's limits (0.4, 0.3, 0.2) the EI family is refused with the limit named."""
    with pytest.raises(ShaperDesignError, match=str(ref.KLIPPER_MAX_DAMPING[name])):
        d.design(name, frequency_hz=1.0, damping_ratio=ref.KLIPPER_MAX_DAMPING[name] + 0.05)


@pytest.mark.parametrize(('name', 'periods'), [
    ('zv', 0.5), ('zvd', 1.0), ('mzv', 0.75), ('one-piece', 1.0), ('two-piece', 2.0),
    ('four-piece', 2.0)])
@pytest.mark.parametrize(('z', 't1'), [(0.0, 0.5), (0.05, 0.500626174), (0.1, 0.502518908),
                                       (0.2, 0.510310363)])
def test_durations_in_damped_periods(name, periods, z, t1):
    """Durations T1/2, T1, 2T1 (book 2.41-2.89) with T1 = 1/(f sqrt(1 - z^2)) at f = 2 Hz, the
    periods typed in (0.5 / sqrt(1 - z^2))."""
    k = d.design(name, frequency_hz=2.0, damping_ratio=z)
    assert_allclose(k.duration_s, periods * t1, rtol=1e-9)


@pytest.mark.parametrize(('name', 'periods'), [('ei', 1.0), ('two-hump-ei', 1.5),
                                               ('three-hump-ei', 2.0)])
def test_undamped_ei_family_durations(name, periods):
    """Undamped EI-type closed forms last T, 1.5 T and 2 T (Singhose)."""
    assert_allclose(d.design(name, frequency_hz=2.0, v_tol=0.1).duration_s, periods * 0.5,
                    rtol=1e-12)


@pytest.mark.parametrize('n', [1, 2, 3, 4])
def test_derivative_family_duration(n):
    """s_nD lasts (n+1) T1 (book Eq. 2.78)."""
    assert_allclose(d.two_piece(frequency_hz=1.0, derivatives=n).duration_s, n + 1.0)


@pytest.mark.parametrize('name', ALL)
@pytest.mark.parametrize('z', DAMPINGS[:3])
def test_unity_gain(name, z):
    """H(0) = 1: every design reaches the commanded set-point (book Eqs. 2.40, 2.63)."""
    k = d.design(name, frequency_hz=0.4, damping_ratio=z)
    assert_allclose(abs(k.transfer(np.array([1e-12j]))[0]), 1.0, atol=1e-9)


@pytest.mark.parametrize('z', [0.05, 0.1, 0.2])
def test_damped_closed_forms(z):
    """Damped identities: ZV amplitudes [1, K]/(1+K); s1 weight u1 = zeta w/(1-M1); s2 = s1*s1."""
    f = 0.8
    w = 2 * np.pi * f
    k_const = np.exp(-z * np.pi / np.sqrt(1 - z * z))
    zv = d.zv(frequency_hz=f, damping_ratio=z)
    assert_allclose(zv.factors[0].amplitudes, [1 / (1 + k_const), k_const / (1 + k_const)])
    m1 = np.exp(-2 * np.pi * z / np.sqrt(1 - z * z))
    s = np.array([0.3j, 1.7 + 0.2j, -0.1 + 2j])
    one = d.one_piece(frequency_hz=f, damping_ratio=z)
    t1 = d.damped_period_s(frequency_hz=f, damping_ratio=z)
    closed = z * w * (1 - m1 * np.exp(-t1 * s)) / ((1 - m1) * (s + z * w))  # Eq. (2.66)
    assert_allclose(one.transfer(s), closed, rtol=1e-12)
    two = d.two_piece(frequency_hz=f, damping_ratio=z)
    assert_allclose(two.transfer(s), closed**2, rtol=1e-12)  # Eq. (2.73)
    zvd = d.zvd(frequency_hz=f, damping_ratio=z)
    assert_allclose([a for _, a in zvd.impulses()],
                    np.array([1, 2 * k_const, k_const**2]) / (1 + k_const) ** 2)


def test_undamped_closed_form_curves():
    """V_ZV = |cos(pi r/2)|, V_ZVD = cos^2, V_1 = |sinc r|, V_2 = sinc^2 r (docs/theory.md 2.1, 3.1-3.2)."""
    r = np.linspace(0.05, 3, 300)
    cases = {'zv': np.abs(np.cos(np.pi * r / 2)), 'zvd': np.cos(np.pi * r / 2) ** 2,
             'one-piece': np.abs(np.sinc(r)), 'two-piece': np.sinc(r) ** 2,
             'four-piece': np.abs(np.sinc(r)) * np.sinc(r / 2) ** 2,
             'ei': np.abs(1.05 / 2 * np.cos(np.pi * r) + 0.95 / 2)}
    for name, expected in cases.items():
        k = d.design(name, frequency_hz=1.0)
        assert_allclose(residual_vibration(k, frequency_hz=r), expected, atol=1e-12)


def test_mei_multipliers_and_band():
    """MEI = ZV(p w) * ZV(q w) with p = 1.1429, q = 0.8584; 5 % band 0.798-1.205 (docs/theory.md 2.2)."""
    k = d.mei(frequency_hz=1.0)
    assert_allclose((k.notes['p'], k.notes['q']), (1.1429, 0.8584), atol=5e-5)
    band = insensitivity_band(k)
    assert_allclose((band.lo, band.hi), (0.798, 1.205), atol=1e-3)
    for mult in (k.notes['p'], k.notes['q']):
        assert v_at(k, mult) < 1e-12


def test_shaper_bands():
    """ZV 0.968-1.032, ZVD 0.856-1.144, EI 0.800-1.200 (docs/theory.md 2.1, 8)."""
    for name, lo, hi in (('zv', 0.968, 1.032), ('zvd', 0.856, 1.144), ('ei', 0.800, 1.200)):
        band = insensitivity_band(d.design(name, frequency_hz=1.0))
        assert_allclose((band.lo, band.hi), (lo, hi), atol=1e-3)


@pytest.mark.parametrize('name', ['two-hump-ei', 'three-hump-ei'])
@pytest.mark.parametrize('vtol', [0.1])
def test_multi_hump_ei_humps(name, vtol):
    """Multi-hump EI closed forms, undamped: two or three humps of height exactly Vtol."""
    k = d.design(name, frequency_hz=1.0, v_tol=vtol)
    r = np.linspace(0.3, 1.7, 140001)
    v = residual_vibration(k, frequency_hz=r)
    peaks = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])) + 1
    assert len(peaks) == {'two-hump-ei': 2, 'three-hump-ei': 3}[name]
    assert_allclose(v[peaks], v[peaks].max(), atol=1e-6)
    if vtol == 0.1:
        assert_allclose(v[peaks], vtol, atol=1e-6)
    else:
        assert v[peaks].max() <= vtol + 1e-6


def test_four_piece_zero_and_zero_slope_at_twice_design():
    """Four-piece: V = 0 at w_m, and V = 0 with zero slope at 2 w_m (book 2.90-2.93)."""
    for z in (0.0, 0.05, 0.1, 0.2):
        k = d.four_piece(frequency_hz=1.0, damping_ratio=z)
        assert v_at(k, 1.0) < 1e-12
        assert v_at(k, 2.0) < 1e-12
        assert v_at(k, 2.0 + 1e-4) < 1e-7  # quadratic touch: a double zero


def test_two_piece_damping_robustness():
    """Designed for zeta_m = 0.1, s2/s2D/s3D stay below 0.99/0.099/0.0099 % over [0, 0.2]."""
    z = np.linspace(0, 0.2, 201)
    for n, peak in ((1, 0.0099), (2, 0.00099), (3, 0.000099)):
        k = d.two_piece(frequency_hz=1.0, damping_ratio=0.1, derivatives=n)
        assert_allclose(damping_curve(k, z).max(), peak, rtol=0.01)


def test_duffing_smoother_zeroes_both_ends_of_the_amplitude_range():
    """Duffing tuning with a one-piece smoother is the book's Duffing smoother B1(w0) * B1(w(a)):
    zero at w0 and at the backbone w0(1 + 3/8 eps a^2) = 2 x 1.1875 Hz for eps 0.5, a 1."""
    from vib_smoother_ros.engine.config import SmootherConfig

    cfg = SmootherConfig.from_mapping({'shaper': 'one-piece', 'tuning': 'duffing',
                                       'frequency_hz': 2.0, 'duffing_epsilon': 0.5,
                                       'duffing_amplitude': 1.0, 'axes': ('angular.z',)})
    k = cfg.design('one-piece', cfg.tunings[0], 1.0)
    f_nl = 2.0 * 1.1875
    assert len(k.factors) == 2
    for f in (2.0, f_nl):
        assert float(residual_vibration(k, frequency_hz=f)) < 1e-12
    between = residual_vibration(k, frequency_hz=np.linspace(2.0, f_nl, 50))
    assert between.max() < 0.01


def test_two_mode_convolution_zeroes_both_modes():
    """Hook + payload: convolving two designs zeroes both modes (docs/theory.md 3.6)."""
    k = convolve(d.zv(frequency_hz=0.46), d.zv(frequency_hz=1.39))
    assert float(residual_vibration(k, frequency_hz=0.46)) < 1e-12
    assert float(residual_vibration(k, frequency_hz=1.39)) < 1e-12
    assert_allclose(k.duration_s, 0.5 / 0.46 + 0.5 / 1.39)


@pytest.mark.parametrize(('kwargs', 'word'), [
    ({'frequency_hz': -1.0}, 'frequency_hz'), ({'frequency_hz': float('nan')}, 'frequency_hz'),
    ({'frequency_hz': 1.0, 'damping_ratio': 1.0}, 'damping_ratio'),
    ({'frequency_hz': 1.0, 'v_tol': 1.5}, 'vtol'), ({'frequency_hz': 1.0, 'v_tol': 0.0}, 'vtol')])
def test_bad_design_input_names_the_argument(kwargs, word):
    """Invalid designs raise ShaperDesignError naming the argument."""
    with pytest.raises(ShaperDesignError, match=word):
        d.design('zv', **kwargs) if word != 'vtol' else d.design('ei', **kwargs)


def test_unknown_shaper_lists_valid_names():
    """An unknown name lists the valid ones."""
    with pytest.raises(ShaperDesignError, match='two-piece'):
        d.design('zq', frequency_hz=1.0)


def test_three_piece_beyond_its_damping_says_why():
    """Three-piece above its damping limit: the message says it has no solution there."""
    with pytest.raises(ShaperDesignError, match='no solution above damping'):
        d.design('three-piece', frequency_hz=1.0, damping_ratio=0.5)


@pytest.mark.parametrize(('z', 'amps', 't_d'), [
    (0.0, [0.29289322, 0.41421356, 0.29289322], 0.5),
    (0.1, [0.36512789, 0.40748935, 0.22738276], 0.50251891)])
def test_mzv_matches_klippers_numbers(z, amps, t_d):
    """MZV as Klipper defines it, evaluated at 2 Hz: amplitudes and times [0, 3/8, 3/4] T_d, the
    numbers typed in."""
    kernel = d.mzv(frequency_hz=2.0, damping_ratio=z)
    assert_allclose([a for _, a in kernel.impulses()], amps, atol=5e-9)
    assert_allclose([t for t, _ in kernel.impulses()], [0, 0.375 * t_d, 0.75 * t_d], atol=5e-9)


@given(st.sampled_from([n for n in ZERO_AT_DESIGN if n != 'two-hump-ei']), st.floats(0.05, 20.0),
       st.floats(0.0, 0.3))
def test_continuous_zero_at_design_for_any_frequency_and_damping(name, f, z):
    """Continuous V at the design point < 1e-9 over f in [0.05, 20] Hz and zeta in [0, 0.3]."""
    assert v_at(d.design(name, frequency_hz=f, damping_ratio=z), 1.0) < 1e-9


def test_three_piece_says_where_its_vtol_ends():
    """Review finding: above vtol ~0.22 the three-piece failed with internal messages ("box
    duration must be positive", a raw solver message) and, damped, advised a higher vtol, which
    fails too.  The solution exists up to THREE_PIECE_MAX_VTOL, and the error says so."""
    assert d.three_piece(frequency_hz=1.0, v_tol=0.21).notes['P'] > 5.0  # a box of T/P, shrinking
    for v_tol in (d.THREE_PIECE_MAX_VTOL + 0.003, 0.25, 0.3, 0.4):
        with pytest.raises(ShaperDesignError, match=r'exists up to vtol ~0\.217'):
            d.three_piece(frequency_hz=1.0, v_tol=v_tol)
    with pytest.raises(ShaperDesignError, match='exists up to vtol'):
        d.three_piece(frequency_hz=1.0, v_tol=0.3, damping_ratio=0.01)
    with pytest.raises(ShaperDesignError) as err:
        d.three_piece(frequency_hz=1.0, damping_ratio=0.35)
    assert 'higher vtol' not in str(err.value)


def test_a_damped_ei_off_the_fits_vtol_names_what_to_change():
    """Review finding: a damped EI at vtol 0.001 failed with "the reference fit has no bounded
    band at this damping", naming neither the shaper nor what to change."""
    with pytest.raises(ShaperDesignError,
                       match=r'ei at damping 0\.02 and vtol 0\.001: .* use vtol 0\.05'):
        d.ei(frequency_hz=1.0, damping_ratio=0.02, v_tol=0.001)
    assert d.ei(frequency_hz=1.0, damping_ratio=0.02).damping_ratio == 0.02  # at 5 % it designs
