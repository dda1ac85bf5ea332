"""vib-smoother identify: accuracy on bags from every plant with hidden parameters (0.005 rad rms
swing-sensor noise, 1 cm length noise, light wind), the written tuning, and bad bags."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from test.inprocess import cli
from vib_smoother_ros import codec
from vib_smoother_ros.bags.commissioning import START_NS as T0
from vib_smoother_ros.bags.commissioning import commissioning_bag
from vib_smoother_ros.bags.identify import IdentifyError, identify
from vib_smoother_ros.bags.io import iter_messages, open_writer
from vib_smoother_ros.engine.settings import smoother_from_files
from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.registry import PLANT_NAMES, make_plant
from vib_smoother_ros.shaping.tuning import pendulum_hz
from vib_smoother_ros.types import NS_PER_S

WIND = {'wind_force_x_n': 20.0, 'gust_force_n': 2.0}  # light wind: 0.04 m/s^2 on the load
# plant: (hidden parameters, recorded cable lengths or None, axis, speed, swing noise, rate)
CASES = {
    'bridge_crane': ({'cable_length_m': 6.0, 'hook_offset_m': 0.6, 'damping_per_s': 0.02,
                      'planar': True, **WIND}, [6.0, 9.0], 'linear.x', 0.3, 0.005, 50.0),
    'double_pendulum': ({'cable_length_m': 5.0, 'rigging_length_m': 2.0, 'hook_mass_kg': 200.0,
                         'payload_mass_kg': 200.0, 'damping_per_s': 0.01, 'planar': True,
                         'drive_max_acceleration': 5.0, **WIND}, [5.0, 8.0], 'linear.x', 0.5,
                        0.005, 50.0),
    'distributed_payload': ({}, None, 'linear.x', 0.3, 0.005, 50.0),
    'tower_crane': ({'cable_length_m': 10.0, 'hook_offset_m': 0.4, 'damping_per_s': 0.02,
                     **WIND}, [10.0, 14.0], 'linear.x', 0.3, 0.005, 50.0),
    'dual_crane': ({'damping_per_s': 0.02, 'planar': True}, [5.0, 8.0], 'linear.x', 0.3, 0.005,
                   50.0),
    'quadrotor_slung_load': ({}, None, 'linear.x', 0.5, 0.005, 50.0),
    'helicopter_slung_load': ({}, None, 'linear.x', 2.0, 0.005, 50.0),
    'quadrotor_slung_container': ({}, None, 'linear.x', 0.5, 0.005, 50.0),
    'flexible_link': ({'frequency_hz': 5.0}, None, 'angular.z', 0.5, 5e-6, 200.0),  # [m]
    'sloshing_tank': ({'slosh_damping_ratio': 0.01}, None, 'linear.x', 0.1, 0.001, 50.0),  # [m]
    'pendulum_sloshing': ({}, None, 'linear.x', 0.3, 0.005, 50.0),
    'link_sloshing': ({}, None, 'angular.z', 0.2, 5e-6, 200.0),  # [m]
}

@pytest.fixture(scope='module', params=sorted(CASES))
def case(request, tmp_path_factory):
    name = request.param
    params, lengths, axis, speed, noise, rate = CASES[name]
    bag = commissioning_bag(tmp_path_factory.mktemp(name) / 'bag', name, params,
                            lengths=lengths, axis=axis, speed=speed, swing_noise=noise,
                            rate_hz=rate,
                            swing_s=10.0 if name in ('flexible_link', 'link_sloshing') else 30.0)
    return name, params, lengths, axis, bag


def test_every_plant_has_a_commissioning_case():
    assert set(CASES) == set(PLANT_NAMES)


def truth(name, params, length):
    """The plant's own linearised modes at a cable length: (f1, zeta1), (f2, zeta2)..."""
    extra = {} if length is None else {'cable_length_m': length}
    return modes(make_plant(name, {**params, **extra})).oscillatory


def test_identify_accuracy_on_every_plant(case):
    """Frequency within 0.5 %, damping within 0.005, rigging offset within 5 cm, second mode
    (double pendulum) within 0.5 %, from four moves at two cable lengths (one for plants
    whose cable is fixed, none for the link)."""
    name, params, lengths, axis, bag = case
    ident = identify([bag], axis=axis)
    median = None if lengths is None else float(np.median(lengths))
    (f1, z1), *rest = truth(name, params, median)
    assert ident.frequency_hz == pytest.approx(f1, rel=0.005)
    assert abs(ident.damping_ratio - z1) <= 0.005
    assert len(ident.segments) >= 2
    if name in ('bridge_crane', 'tower_crane', 'dual_crane'):
        assert ident.tuning == 'pendulum'
        assert abs(ident.rigging_offset_m - params.get('hook_offset_m', 0.0)) <= 0.05
    elif name == 'double_pendulum':
        assert ident.tuning == 'double_pendulum'
        assert ident.second_frequency_hz == pytest.approx(rest[0][0], rel=0.005)
        assert ident.second_length_m == pytest.approx(params['rigging_length_m'], rel=0.05)
        assert ident.mass_ratio == pytest.approx(
            params['payload_mass_kg'] / params['hook_mass_kg'], rel=0.1)
    else:
        assert ident.tuning == 'frequency'
        assert ident.rigging_offset_m is None
    for row in ident.rating:  # the model explains the residuals the bag shows
        assert row['model_residual_rad'] == pytest.approx(row['measured_residual_rad'],
                                                          rel=0.3, abs=0.005)


def test_the_json_the_yaml_and_the_plot(case, tmp_path):
    """--json has the documented keys; --output writes a smoother: section that the node's
    loader reads and that reproduces the identified frequency; --plot writes a PNG."""
    *_, axis, bag = case
    out, png = tmp_path / 'tuned.yaml', tmp_path / 'fit.png'
    p = cli('identify', bag, '--axis', axis, '--json', '--output', out, '--plot', png)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    for key in ('frequency_hz', 'damping_ratio', 'rigging_offset_m', 'tuning', 'segments'):
        assert key in got
    assert set(got['segments'][0]) >= {'t_start_s', 'cable_length_m', 'frequency_hz',
                                       'damping_ratio'}
    if got['tuning'] == 'double_pendulum':
        assert {'second_frequency_hz', 'second_length_m', 'mass_ratio'} <= set(got)
    section = yaml.safe_load(out.read_text())['smoother']['ros__parameters']
    assert section['tuning'] == got['tuning']
    config, _, warnings = smoother_from_files([out])
    assert not warnings
    assert png.stat().st_size > 10_000
    if got['tuning'] == 'pendulum':  # the node, at the median length, designs at the frequency
        length = got['median_length_m']
        assert pendulum_hz(length_m=length + config.rigging_offset_m) == pytest.approx(
            got['frequency_hz'], rel=1e-5)
    elif got['tuning'] == 'frequency':
        assert config.frequency_hz == pytest.approx(got['frequency_hz'], rel=1e-5)


def _bag(path, messages):
    with open_writer(path) as w:
        for topic, msgtype, ns, data in messages:
            w.write(topic, msgtype, ns, data)
    return path


def _joint(ns, value):
    return ('/joint_states', codec.JOINT_STATE, ns, codec.joint_state(ns, ['swing_x'], [value]))


def test_unsuitable_bags_are_one_line_errors(tmp_path):
    """Too short, no free swing, no swing topic, no drive command, a damaged message: one line
    naming what is missing, exit 2 from the command line."""
    period = 20_000_000
    zero = codec.twist([0.0] * 6)
    short = _bag(tmp_path / 'short', [m for k in range(5) for m in (
        _joint(T0 + k * period, 0.01), ('/cmd_vel_smoothed', codec.TWIST, T0 + k * period, zero))])
    busy = _bag(tmp_path / 'busy', [m for k in range(2000) for m in (
        _joint(T0 + k * period, 0.05 * math.sin(k / 10)),
        ('/cmd_vel_smoothed', codec.TWIST, T0 + k * period,
         codec.twist([0.1 * (k % 7), 0, 0, 0, 0, 0])))])
    no_swing = _bag(tmp_path / 'no_swing', [('/cmd_vel', codec.TWIST, T0, zero)])
    no_command = _bag(tmp_path / 'no_cmd', [_joint(T0 + k * period, 0.0) for k in range(50)])
    nan_swing = _bag(tmp_path / 'nan_swing', [m for k in range(2000) for m in (  # review finding
        _joint(T0 + k * period, math.nan if k == 700 else 0.05 * math.cos(k / 10)),
        ('/cmd_vel_smoothed', codec.TWIST, T0 + k * period, zero))])
    damaged = _bag(tmp_path / 'damaged', [('/cmd_vel_smoothed', codec.TWIST, T0, zero),
                                          ('/joint_states', codec.JOINT_STATE, T0 + 1,
                                           b'\x00\x01\x00\x00\x01')])
    expected = {short: 'sample', busy: 'no free swing', no_swing: 'no swing topic',
                no_command: 'no drive command', damaged: 'damaged', nan_swing: 'non-finite'}
    for bag, words in expected.items():
        with pytest.raises(IdentifyError, match=words):
            identify([bag])
        p = cli('identify', bag)
        assert p.returncode == 2
        assert p.stderr.count('\n') == 1, p.stderr
        assert words in p.stderr
    p = cli('identify', tmp_path / 'missing')
    assert p.returncode == 2
    assert p.stderr.count('\n') == 1, p.stderr
    with pytest.raises(IdentifyError, match='no length topic /nosuch'):  # named: must be there
        identify([short], length_topic='/nosuch')
    with pytest.raises(IdentifyError, match='a cable length is std_msgs/msg/Float64'):
        identify([short], length_topic='/cmd_vel_smoothed')


@pytest.fixture(scope='module')
def crane_bag(tmp_path_factory):
    """The bridge crane's commissioning recording (four moves at 6 m and 9 m) and its rating."""
    params, lengths, axis, speed, noise, rate = CASES['bridge_crane']
    bag = commissioning_bag(tmp_path_factory.mktemp('crane') / 'bag', 'bridge_crane', params,
                            lengths=lengths, axis=axis, speed=speed, swing_noise=noise,
                            rate_hz=rate)
    return bag, identify([bag]).rating


def _copy(src, dst, keep):
    """``src`` rewritten to ``dst``, each message ``m`` written ``keep(m)`` times (0-2)."""
    from vib_smoother_ros.bags.io import iter_messages

    return _bag(dst, [(m.topic, m.msgtype, m.stamp_ns, m.data) for m in iter_messages(src)
                      for _ in range(keep(m))])


COMMANDS = ('/cmd_vel', '/cmd_vel_smoothed')


def test_the_rating_holds_each_command_until_the_next(crane_bag, tmp_path):
    """Review findings: a stamp written twice made the grid step 0 (a traceback); commands
    logged only when they change cut the rating grid at the last change (0.0081 measured against
    0.0963); one latched command made the step NaN (a traceback).  Commands hold until the next
    sample: the rating is the fixed-rate recording's, and one command gives no rating."""
    bag, rating = crane_bag
    assert len(rating) == 4
    twice = identify([_copy(bag, tmp_path / 'twice', lambda m: 1 + (m.topic in COMMANDS))])
    last = {}

    def changed(m):
        new = m.topic not in COMMANDS or last.get(m.topic) != m.data
        last[m.topic] = m.data
        return int(new)

    sparse = identify([_copy(bag, tmp_path / 'sparse', changed)])
    for other in (twice.rating, sparse.rating):
        assert len(other) == 4
        for a, b in zip(rating, other, strict=True):
            assert b['move_start_s'] == a['move_start_s']
            assert b['measured_residual_rad'] == pytest.approx(a['measured_residual_rad'],
                                                               rel=1e-6)
    seen = set()

    def once_in_free_swing(m):  # between the first two moves, one (zero) command latched
        t = (m.stamp_ns - T0) / 1e9
        new = m.topic not in COMMANDS or m.topic not in seen
        seen.update([m.topic] if 4.0 < t < 32.0 else [])
        return int(new and 4.0 < t < 32.0)

    once = identify([_copy(bag, tmp_path / 'once', once_in_free_swing)])
    assert once.rating == []
    assert once.frequency_hz == pytest.approx(pendulum_hz(length_m=6.6), rel=0.01)


def test_a_move_running_at_the_end_ends_the_window_of_the_one_before(crane_bag, tmp_path):
    """Review finding: a bag cut 1.5 s into its second move lost that move and rated the first
    over the second's motion (0.0342 measured against 0.0709).  The running move is not rated
    and ends the first one's window."""
    bag, rating = crane_bag
    second = T0 + round((rating[1]['move_start_s'] + 1.5) * 1e9)
    cut = identify([_copy(bag, tmp_path / 'cut', lambda m: int(m.stamp_ns < second))]).rating
    assert len(cut) == 1
    assert cut[0]['measured_residual_rad'] == pytest.approx(rating[0]['measured_residual_rad'],
                                                            rel=1e-6)


def test_a_command_topic_of_another_type_is_refused(crane_bag):
    """Review finding: ``--command-topic /joint_states`` read JointState bytes as a Twist and
    rated the tuning on them; it is one line, as a wrong length topic is."""
    bag, _ = crane_bag
    with pytest.raises(IdentifyError, match='a command is geometry_msgs/msg/Twist'):
        identify([bag], command_topic='/joint_states')
    p = cli('identify', bag, '--command-topic', '/joint_states')
    assert p.returncode == 2
    assert p.stderr.count('\n') == 1, p.stderr


def test_a_gap_longer_than_max_gap_is_refused(crane_bag, tmp_path):
    """Review finding: identify had no --max-gap, and a message stamped 10^7 s late made the
    rating's grid span it: killed for memory after a minute.  A 698 s pause is refused under the
    default 600 s in one line, and read under --max-gap 800."""
    from vib_smoother_ros.bags.io import iter_messages

    bag, _ = crane_bag
    end = max(m.stamp_ns for m in iter_messages(bag))
    late = [(m.topic, m.msgtype, m.stamp_ns + 700 * NS_PER_S, m.data) for m in iter_messages(bag)
            if m.stamp_ns > end - 2 * NS_PER_S]
    paused = _bag(tmp_path / 'paused', [*((m.topic, m.msgtype, m.stamp_ns, m.data)
                                          for m in iter_messages(bag)), *late])
    p = cli('identify', paused)
    assert p.returncode == 2
    assert p.stderr.count('\n') == 1, p.stderr
    assert 'a gap of 698' in p.stderr
    assert 'give --max-gap' in p.stderr
    assert cli('identify', paused, '--max-gap', '800').returncode == 0
    # a topic identify does not read, recorded long before the rest: no gap for identify
    start = min(m.stamp_ns for m in iter_messages(bag))
    early = _bag(tmp_path / 'early', [('/other', codec.FLOAT64, start - 700 * NS_PER_S,
                                       codec.float64(1.0)),
                                      *((m.topic, m.msgtype, m.stamp_ns, m.data)
                                        for m in iter_messages(bag))])
    assert cli('identify', early).returncode == 0


def test_a_bag_named_twice_is_refused(crane_bag, tmp_path):
    """Review finding: ``identify r2 r2`` fitted one bag's segments twice (twice the evidence
    for one recording).  One line, exit 2, nothing written."""
    bag, _ = crane_bag
    p = cli('identify', bag, bag, '--output', tmp_path / 'tuning.yaml')
    assert p.returncode == 2
    assert p.stderr.count('\n') == 1, p.stderr
    assert 'the bag is named twice' in p.stderr
    assert not (tmp_path / 'tuning.yaml').exists()


def test_an_axis_whose_swing_the_bag_lacks_is_refused(crane_bag):
    """Walkthrough finding: ``--axis angular.z`` on a bridge crane's bag fell back to swing_x and
    reported the trolley's swing as the slew's; it names the joints it looked for instead."""
    bag, _ = crane_bag
    with pytest.raises(IdentifyError, match='no joint swing_tangential or tip_deflection'):
        identify([bag], axis='angular.z')


@pytest.mark.parametrize(('two_modes', 'tuning'), [((False, True), 'pendulum'),
                                                  ((False, True, True), 'double_pendulum')])
def test_a_second_mode_in_half_the_segments_is_not_a_double_pendulum(two_modes, tuning):
    """Mutation survivor: the mode choice (a second mode in *most* segments) could become "in
    half" unnoticed.  One two-mode segment of two stays a pendulum; two of three are a double
    pendulum."""
    from vib_smoother_ros.bags.identify import Segment, _combine
    from vib_smoother_ros.shaping.tuning import double_pendulum_hz

    segments = []
    for hook, second in zip((5.0, 8.0, 11.0), two_modes, strict=False):
        f1, f2 = double_pendulum_hz(hook_length_m=hook, rigging_length_m=1.0, mass_ratio=0.5)
        segments.append(Segment('b', 0.0, 30.0, hook, f1, 1e-4, 0.0, 1e-3, 0.05,
                                f2 if second else None, 0.0 if second else None))
    assert _combine(segments).tuning == tuning


def test_one_cable_length_gives_the_pendulum_law_with_a_note(tmp_path):
    """Review finding: a crane recorded at one cable length was identified as ``tuning:
    frequency``, and the params written turned off the smoother's retune from the cable length
    (4.7x the residual swing on a bag that hoists).  One length gives the rigging offset under
    the assumed pendulum law; a note says it was not checked."""
    params, _, axis, speed, noise, rate = CASES['bridge_crane']
    bag = commissioning_bag(tmp_path / 'bag', 'bridge_crane', params, lengths=[6.0], axis=axis,
                            speed=speed, swing_noise=noise, rate_hz=rate)
    ident = identify([bag])
    assert ident.tuning == 'pendulum'
    assert abs(ident.rigging_offset_m - params['hook_offset_m']) <= 0.05
    assert ident.notes == ['one cable length recorded (6.000 m): the rigging offset assumes the '
                           'pendulum law; record moves at a second length to check it']
    p = cli('identify', bag)
    assert p.returncode == 0, p.stderr
    assert f'note: {ident.notes[0]}' in p.stdout


def test_a_swing_faster_than_a_pendulum_of_its_one_length_keeps_its_frequency():
    """At one length, a swing faster than any pendulum of it (here 0.3 Hz on 5 m: an offset of
    -2.24 m) is no pendulum: its frequency is reported, with a note that the tuning written
    does not follow the cable."""
    from vib_smoother_ros.bags.identify import Segment, _combine

    segments = [Segment('b', 0.0, 30.0, 5.0, 0.3, 1e-4, 0.01, 1e-3, 0.05)] * 2
    ident = _combine(segments)
    assert (ident.tuning, ident.frequency_hz, ident.rigging_offset_m) == ('frequency', 0.3, None)
    assert 'does not follow the cable length' in ident.notes[0]


def test_a_replay_is_identified_from_its_plants_cable(crane_bag, tmp_path):
    """Review finding: a bag replayed with a plant keeps the recorded ``/cable_length`` beside
    the plant's ``/plant/cable_length``, and identify read the recorded one, though the swing is
    the plant's: a rigging offset of 1.28 m for 0.6.  The plant's cable is read by default."""
    from vib_smoother_ros.messages import PLANT_CABLE_LENGTH

    bag, _ = crane_bag
    messages = []
    for m in iter_messages(bag):
        if m.topic == '/cable_length':  # the plant's, and a recorded one 3 m longer
            messages.append((PLANT_CABLE_LENGTH, m.msgtype, m.stamp_ns, m.data))
            m = m._replace(data=codec.float64(codec.read_float64(m.data) + 3.0))
        messages.append((m.topic, m.msgtype, m.stamp_ns, m.data))
    replayed = _bag(tmp_path / 'replayed', messages)
    truth = identify([bag])
    got = identify([replayed])
    assert got.rigging_offset_m == truth.rigging_offset_m
    assert identify([replayed], length_topic='/cable_length').rigging_offset_m < 0.0  # named


def test_a_noiseless_single_pendulum_has_no_second_mode(tmp_path):
    """Review finding: on a simulated swing without noise the standard errors have no floor, and
    a pendulum's third harmonic (6e-5 of its swing) counted as a second mode: a single pendulum
    came out a double one, with a rigging of 1.8 m and its real 0.6 m offset lost."""
    params = {'cable_length_m': 6.0, 'hook_offset_m': 0.6, 'planar': True}
    bag = commissioning_bag(tmp_path / 'bag', 'bridge_crane', params, lengths=[6.0, 9.0],
                            swing_noise=0.0, length_noise_m=0.0)
    ident = identify([bag])
    assert ident.tuning == 'pendulum'
    assert all(s.second_frequency_hz is None for s in ident.segments)
    assert ident.rigging_offset_m == pytest.approx(0.6, abs=0.005)


def test_moves_cut_short_are_not_rated(tmp_path):
    """Review finding: inching (pulses 3 s apart under a 9 s kernel) has moves cut short by the
    next, with no residual to measure, and the rating printed them as ``nan / nan``."""
    from vib_smoother_ros.bags.replay import replay

    root = Path(__file__).resolve().parents[2]
    out = tmp_path / 'inching'
    replay(root / 'bags' / 'inching', root / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    rating = identify([out]).rating
    assert [r['move_start_s'] for r in rating] == [pytest.approx(17.0, abs=0.1)]  # the last
    assert all(math.isfinite(r['measured_residual_rad']) for r in rating)


def _spherical_pendulum(length_m, a, b, seconds=60.0, rate_hz=50.0):
    """solve_ivp of a point mass on a rigid rod from a fixed pivot (Cartesian, the rod's tension
    from the constraint), started at angle a [rad] in x with the speed of a swing of b [rad] in
    y: the swing angles atan2(r_x, -r_z), atan2(r_y, -r_z) plant_node publishes."""
    from scipy.integrate import solve_ivp

    from vib_smoother_ros.types import G

    def f(_t, s):
        r, v = s[:3], s[3:]
        tension = (v @ v - G * r[2]) / length_m**2  # keeps r.a + v.v = 0 on |r| = L
        return np.r_[v, -tension * r - [0.0, 0.0, G]]

    w0 = math.sqrt(G / length_m)
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    s0 = [length_m * math.sin(a), 0.0, -length_m * math.cos(a), 0.0, b * length_m * w0, 0.0]
    r = solve_ivp(f, (0.0, seconds), s0, t_eval=t, method='DOP853', rtol=1e-11, atol=1e-11).y
    return t, np.arctan2(r[0], -r[2]), np.arctan2(r[1], -r[2])


@pytest.mark.parametrize(('a', 'b'), [(0.2, 0.0), (0.2, 0.1), (0.15, 0.15), (0.3, 0.05)])
def test_a_swing_in_both_planes_is_identified_at_the_pendulums_frequency(tmp_path, a, b):
    """A free spherical pendulum (solve_ivp, the reference) whose orbit is an ellipse of a x b
    rad: its orbit precesses, and identify, fitting swing_x alone, read it up to 0.7 % fast
    (a bridge crane's random teleoperation in bypass, 1.1 % fast, 'faster than a pendulum' and a
    damping of 0.006 where there is none).  Made planar first, it is within 3e-5."""
    length = 5.0
    t, sx, sy = _spherical_pendulum(length, a, b)
    bag = tmp_path / 'sph'
    with open_writer(bag) as w:
        for k, tk in enumerate(t):
            stamp = T0 + round(tk * NS_PER_S)
            w.write('/joint_states', codec.JOINT_STATE, stamp,
                    codec.joint_state(stamp, ['swing_x', 'swing_y'], [sx[k], sy[k]]))
            if k % 5 == 0:
                w.write('/cmd_vel_smoothed', codec.TWIST, stamp, codec.twist([0.0] * 6))
                w.write('/cable_length', codec.FLOAT64, stamp, codec.float64(length))
    ident = identify([bag])
    true = pendulum_hz(length_m=length)
    assert abs(ident.segments[0].frequency_hz / true - 1.0) < 3e-5
    assert abs(ident.damping_ratio) < 1e-4


def test_the_closed_form_transition_is_the_matrix_exponential():
    """model_swing's closed-form e^(Ah) against scipy's expm (the reference it replaced): an
    oscillation, heavy damping, critical damping, a pumped growth and tiny steps."""
    from scipy.linalg import expm

    from vib_smoother_ros.bags.identify import oscillator_transition
    rng = np.random.default_rng(3)
    w = np.r_[rng.uniform(0.1, 40.0, 200), 2.0, 2.0, 2.0, 1.0]
    c = np.r_[rng.uniform(-1.0, 90.0, 200), 4.0, 4.0 + 1e-9, -0.3, 0.0]
    h = np.r_[rng.uniform(1e-6, 0.5, 200), 0.01, 0.02, 0.1, 1e-9]
    got = oscillator_transition(w, c, h)
    for k in range(w.size):
        ref = expm(np.array([[0.0, 1.0], [-w[k] ** 2, -c[k]]]) * h[k]).ravel()
        assert got[k] == pytest.approx(ref, rel=1e-9, abs=1e-12), k
