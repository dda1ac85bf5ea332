"""smoother_node as a separate process over real DDS (loopback), from its console script."""

import math
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, Float64

from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
ESTOP = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)
WARN = b'\x01'  # diagnostic_msgs/DiagnosticStatus.WARN as rclpy gives it (a byte)
BASE = {'cable_length_m': 1.0, 'max_acceleration': [1000.0] * 6, 'length_timeout_s': 0.0}


def ros_args(values):
    out = []
    for k, v in values.items():
        out += ['-p', f'{k}:={list(v) if isinstance(v, tuple) else v}']
    return out


class Harness:
    """Test-side publishers and recorders around one smoother_node process."""

    def __init__(self, ros, procs, values, stamped=False):
        self.ros = ros
        self.values = {**BASE, **values}
        self.proc = procs.start('smoother_node', *ros_args(self.values), name='smoother')
        n = ros.node
        self.type = TwistStamped if stamped else Twist
        self.out = []
        self.diag = []
        n.create_subscription(self.type, 'cmd_vel_smoothed', self.out.append, RELIABLE)
        n.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, RELIABLE)
        self.cmd = n.create_publisher(self.type, 'cmd_vel', 10)
        self.length = n.create_publisher(Float64, 'cable_length', 10)
        self.estop = n.create_publisher(Bool, 'estop', ESTOP)
        ros.wait_matched(self.cmd)
        ros.spin_until(lambda: len(self.out) > 0, 10.0, 'the first output tick')

    def x(self, msg):
        return (msg.twist if self.type is TwistStamped else msg).linear.x

    def send(self, vx, seconds, rate=50.0):
        """Publish vx at ``rate`` for ``seconds`` while spinning."""
        for _ in range(int(seconds * rate)):
            m = self.type()
            (m.twist if self.type is TwistStamped else m).linear.x = float(vx)
            self.cmd.publish(m)
            self.ros.spin_for(1.0 / rate)

    def xs(self):
        return np.array([self.x(m) for m in self.out])

    def axis_value(self, axis, key):
        for arr in reversed(self.diag):
            for s in arr.status:
                if s.name.endswith(axis):
                    return {kv.key: kv.value for kv in s.values}.get(key)
        return None

    def engine_value(self, key):
        return self.axis_value('engine', key)

    def tuned_to(self, length):
        """Publish a cable length; True once the design is the pendulum at that length."""
        self.length.publish(Float64(data=length))
        f = self.axis_value('linear.x', 'frequency_hz')
        return f is not None and abs(float(f) - math.sqrt(9.81 / length) / (2 * math.pi)) < 1e-4


def offline_step_response(values, vx, n):
    driver = Driver(SmootherConfig.from_mapping({**BASE, **values}))
    out = []
    for k in range(n):
        driver.command(k * 10_000_000, [vx, 0, 0, 0, 0, 0])
        out.append(driver.tick(k * 10_000_000).command[0])
    return np.array(out)


@pytest.mark.ros
@pytest.mark.serial  # live timing: beside the parallel suite it missed 21-24 of 400 ticks
def test_step_comes_out_shaped_sample_by_sample(ros, procs):
    """A step on cmd_vel comes out equal, sample by sample, to the engine run offline.

    When the node's timer fires late it runs the missed ticks and publishes the last one, so the
    published samples are the offline sequence in order, with any late ticks left out (counted
    in diagnostics as late_ticks).
    """
    h = Harness(ros, procs, {})
    h.send(0.5, 5.0)
    got = h.xs()
    got = got[int(np.flatnonzero(got != 0.0)[0]):][:400]  # two-piece at 1 m: 2 T1 = 4.01 s
    ref = offline_step_response({}, 0.5, 700)
    ref = ref[int(np.flatnonzero(ref != 0.0)[0]):]
    j, skipped = 0, 0
    for value in got:
        while j < ref.size and abs(ref[j] - value) > 1e-12:
            j += 1
            skipped += 1
        assert j < ref.size, f'published {value!r} is not the next offline sample'
        j += 1
    assert got.size > 350
    late = int(h.engine_value('late_ticks'))
    assert skipped <= late + 1  # every gap is a late tick the node reported
    assert skipped <= 0.05 * got.size
    assert got[-1] == pytest.approx(0.5, abs=1e-3)


@pytest.mark.ros
def test_cable_length_topic_retunes(ros, procs):
    """A cable_length measurement retunes the design (diagnostics report the new frequency)."""
    h = Harness(ros, procs, {'max_length_rate_mps': 100.0})
    ros.spin_until(lambda: h.tuned_to(4.0), 10.0, 'a retune to 4 m')


@pytest.mark.ros
def test_cable_length_m_set_while_a_stream_is_live_says_it_has_no_effect(ros, procs):
    """With a live cable_length stream, setting cable_length_m changes nothing: the node logs a
    WARN saying so and the diagnostics say so (WARN).  Once the stream goes stale the fallback
    stands in, not the parameter, and both say that (a live review: the line said the parameter
    stood in then, and the diagnostics that the stale stream was live)."""
    h = Harness(ros, procs, {'max_length_rate_mps': 100.0, 'length_timeout_s': 1.0})
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(lambda: client.services_are_ready(), 10.0, 'parameter services')
    ros.spin_until(lambda: h.tuned_to(4.0), 10.0, 'the measured length in force')
    fut = client.set_parameters([Parameter('cable_length_m', value=9.0)])
    ros.spin_until(fut.done, 10.0, 'set_parameters')
    assert fut.result().results[0].successful

    def flagged():
        h.length.publish(Float64(data=4.0))
        return any(s.name.endswith(': engine') and s.level == WARN
                   and 'cable_length_m ignored' in s.message for s in h.diag[-1].status)

    ros.spin_until(flagged, 10.0, 'WARN "cable_length_m ignored" in diagnostics')
    assert h.tuned_to(4.0)  # still designed at the measured length
    ros.spin_until(lambda: 'has no effect while the cable_length stream is live'
                   in procs.log('smoother'), 5.0, 'the WARN line')
    assert 'once the stream goes stale the robust fallback' in procs.log('smoother')

    def stale():  # the stream stopped
        return any(s.name.endswith(': engine') and 'the fallback stands in for the stale '
                   'stream' in s.message for s in h.diag[-1].status)
    ros.spin_until(stale, 10.0, 'the stale stream named in diagnostics')


@pytest.mark.ros
def test_set_parameters_retunes_and_refuses_bad_values_with_reasons(ros, procs):
    """A parameter client retunes the live node; bad values are refused with a reason."""
    h = Harness(ros, procs, {})
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(lambda: client.services_are_ready(), 10.0, 'parameter services')

    def set_params(*params):
        fut = client.set_parameters(list(params))
        ros.spin_until(fut.done, 10.0, 'set_parameters')
        return fut.result().results

    ok = set_params(Parameter('shaper', value='zv'), Parameter('cable_length_m', value=2.5))
    assert all(r.successful for r in ok)
    ros.spin_until(lambda: h.axis_value('linear.x', 'shaper') == 'zv', 5.0, 'shaper zv')
    assert float(h.axis_value('linear.x', 'frequency_hz')) == pytest.approx(
        math.sqrt(9.81 / 2.5) / (2 * math.pi), rel=1e-5)
    bad = set_params(Parameter('damping_ratio', value=1.5))[0]
    assert not bad.successful
    assert 'damping_ratio' in bad.reason or 'Max' in bad.reason
    bad = set_params(Parameter('min_length_m', value=100.0))[0]
    assert not bad.successful
    assert 'min_length_m' in bad.reason
    bad = set_params(Parameter('shaper', value='bogus'))[0]
    assert not bad.successful
    assert 'shaper' in bad.reason
    bad = set_params(Parameter('rate_hz', value=200.0))[0]
    assert not bad.successful  # read-only
    bad = set_params(Parameter('hoist_axis', value='linear.z'))[0]
    assert not bad.successful  # read-only: its first load would hold a tick (a stall)
    fut = client.get_parameters(['shaper', 'min_length_m'])
    ros.spin_until(fut.done, 10.0, 'get_parameters')
    shaper, min_length = fut.result().values
    assert shaper.string_value == 'zv'
    assert min_length.double_value == 0.5  # unchanged


@pytest.mark.ros
def test_estop_zeroes_within_one_tick_latches_and_releases(ros, procs):
    """E-stop: zero output within one tick, commands ignored while latched, explicit release."""
    h = Harness(ros, procs, {})
    h.send(0.5, 2.0)
    assert h.x(h.out[-1]) > 0.1
    before = len(h.out)
    h.estop.publish(Bool(data=True))
    ros.spin_until(lambda: any(h.x(m) == 0.0 for m in h.out[before:]), 2.0, 'a zero output')
    after = [h.x(m) for m in h.out[before:]]
    first_zero = after.index(0.0)
    assert first_zero <= 2  # at most the tick in flight when the e-stop arrived
    h.send(0.5, 1.0)  # ignored while latched
    assert all(h.x(m) == 0.0 for m in h.out[before + first_zero:])
    assert int(h.engine_value('ignored_while_latched')) > 0
    h.estop.publish(Bool(data=False))
    h.send(0.5, 0.5)  # still latched: release needs a command at zero first
    assert h.x(h.out[-1]) == 0.0
    h.send(0.0, 0.2)
    h.send(0.5, 1.0)
    assert h.x(h.out[-1]) > 0.0


@pytest.mark.ros
def test_an_estop_republished_and_released_is_one_engage_and_one_release(ros, procs):
    """A live review: a panel that republishes its state (README, Limitations) sent engaged,
    engaged again 0.2 s later, then released; every sample reaches both e-stop subscriptions,
    and where the copies interleaved, the late copy of the repeat re-engaged the node after its
    release: 26-32 log lines, ERRORs included, for 10 presses.  One line per change now."""
    h = Harness(ros, procs, {})
    h.send(0.0, 0.5)
    for _ in range(10):
        h.estop.publish(Bool(data=True))
        h.send(0.0, 0.2)
        h.estop.publish(Bool(data=True))
        h.estop.publish(Bool(data=False))
        h.send(0.0, 0.2)
    log = procs.log('smoother')
    assert log.count('e-stop: output zeroed and latched') == 10, log[-3000:]
    assert log.count('e-stop released') == 10


@pytest.mark.ros
def test_command_timeout_gives_a_shaped_stop(ros, procs):
    """No command for command_timeout_s: the output decays through the shaper to exactly 0."""
    h = Harness(ros, procs, {'max_acceleration': [0.5] * 6, 'command_timeout_s': 0.3})
    h.send(0.5, 6.0)
    start = len(h.out)
    ros.spin_until(lambda: h.out and h.x(h.out[-1]) == 0.0, 15.0, 'the stop to finish')
    x = h.xs()[start - 5:]
    steps = np.abs(np.diff(x))
    assert steps.max() <= 10 * (1.1 * 0.5 / 100)  # never a step (late callbacks aside)
    assert np.mean(steps <= 1.1 * 0.5 / 100 + 1e-12) > 0.95
    assert (x > 0.0).sum() > 100  # took > 1 s: shaped, not instant


@pytest.mark.ros
def test_non_finite_inputs_are_refused_and_reported(ros, procs):
    """NaN/Inf commands and lengths do not crash the node and show up in diagnostics."""
    h = Harness(ros, procs, {})
    for bad in (float('nan'), float('inf')):
        m = Twist()
        m.linear.x = bad
        h.cmd.publish(m)
        h.length.publish(Float64(data=bad))
    h.length.publish(Float64(data=-1.0))

    def reported():
        return (h.engine_value('refused_commands') == '2'
                and h.engine_value('refused_lengths') == '3')

    ros.spin_until(reported, 5.0, 'refusal counts in diagnostics')
    h.send(0.3, 1.0)
    assert h.proc.poll() is None
    assert np.all(np.isfinite(h.xs()))


@pytest.mark.ros
def test_keeps_running_under_a_1khz_burst(ros, procs):
    """2000 commands at about 1 kHz: the node stays alive and keeps publishing finite output."""
    h = Harness(ros, procs, {})
    m = Twist()
    m.linear.x = 0.4
    start = time.perf_counter()
    for k in range(2000):  # paced at 1 kHz without spinning in between
        h.cmd.publish(m)
        while time.perf_counter() < start + (k + 1) * 1e-3:
            pass
    ros.spin_for(0.5)
    n = len(h.out)
    ros.spin_for(0.5)
    assert h.proc.poll() is None
    assert len(h.out) > n
    assert np.all(np.isfinite(h.xs()))


@pytest.mark.ros
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signals_end_with_a_shaped_stop(ros, procs, sig):
    """SIGINT and SIGTERM while moving: a shaped stop (no output step), then exit code 0 with
    the last command at zero."""
    h = Harness(ros, procs, {'max_acceleration': [0.5] * 6})
    h.send(0.5, 1.5)
    assert h.x(h.out[-1]) > 0.0
    n = len(h.out)
    h.proc.send_signal(sig)
    ros.spin_until(lambda: h.proc.poll() is not None, 20.0, 'the process to exit')
    ros.spin_for(0.3)
    assert h.proc.returncode == 0
    x = h.xs()[n - 1:]
    assert x[-1] == 0.0
    slew = 1.1 * 0.5 / 100
    steps = np.abs(np.diff(x))
    # a late timer callback publishes the last of the ticks it ran, so a few ticks' worth may
    # arrive at once; a step to zero would be 0.5 m/s at once (100 ticks' worth)
    assert steps.max() <= 10 * slew
    assert np.mean(steps <= slew + 1e-12) > 0.95
    assert (x > 0.0).sum() > 100  # the stop took over a second: shaped
    assert 'Traceback' not in procs.log('smoother')


@pytest.mark.ros
def test_the_final_zero_is_acknowledged_under_fast_dds_defaults(ros, procs):
    """Live review finding: "the final zero was not acknowledged within 1 s" although the
    reader had it.  A reliable reader acknowledges on the writer's next heartbeat, every 3 s by
    Fast DDS's default (1.9-2.7 s measured), so a 1 s wait warned (here in three runs of three).
    The node, here without the test profile's 0.1 s heartbeat, waits FINAL_ACK_S = 3.5 s."""
    procs.env = {k: v for k, v in procs.env.items() if k != 'FASTRTPS_DEFAULT_PROFILES_FILE'}
    h = Harness(ros, procs, {})
    h.send(0.0, 0.5)
    h.proc.send_signal(signal.SIGINT)
    ros.spin_until(lambda: h.proc.poll() is not None, 20.0, 'the process to exit')
    assert h.proc.returncode == 0
    assert h.x(h.out[-1]) == 0.0
    assert 'not acknowledged' not in procs.log('smoother')


@pytest.mark.ros
@pytest.mark.parametrize('moving', [True, False], ids=['during the stop', 'during the wait'])
def test_a_second_signal_ends_the_node_at_once(ros, procs, moving):
    """Review findings: after a second signal the node still waited up to FINAL_ACK_S (3.5 s)
    for the final zero's acknowledgements, which a reader that hangs (here a plant_node stopped
    with SIGSTOP, alive to DDS until its lease ends) never sends; and a second signal during
    that wait (the node was idle at the first) was seen only after it.  A second signal asks
    for the end at once: the wait is FINAL_ACK_HURRIED_S (0.2 s), whenever it comes."""
    h = Harness(ros, procs, {'max_acceleration': [0.5] * 6})
    plant = procs.start('plant_node', name='plant')
    ros.spin_until(lambda: ros.node.count_subscribers('cmd_vel_smoothed') >= 2, 20.0,
                   'plant_node to subscribe')
    h.send(0.5 if moving else 0.0, 1.5)
    plant.send_signal(signal.SIGSTOP)
    try:
        h.proc.send_signal(signal.SIGINT)
        ros.spin_for(0.5)
        assert h.proc.poll() is None  # the shaped stop runs, or the wait for the acknowledgements
        h.proc.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        ros.spin_until(lambda: h.proc.poll() is not None, 20.0, 'the process to exit')
        assert time.monotonic() - t0 < 2.0
    finally:
        plant.send_signal(signal.SIGCONT)
    assert h.proc.returncode == 0
    assert 'the final zero was not acknowledged' in procs.log('smoother')


@pytest.mark.ros
def test_stamped_twist_in_and_out(ros, procs):
    """use_stamped: TwistStamped in and out; outputs carry the publish time and input frame."""
    h = Harness(ros, procs, {'use_stamped': True}, stamped=True)
    for _ in range(50):
        m = TwistStamped()
        m.header.frame_id = 'base_link'
        m.twist.linear.x = 0.3
        h.cmd.publish(m)
        ros.spin_for(0.02)
    last = h.out[-1]
    assert last.header.frame_id == 'base_link'
    assert last.header.stamp.sec > 0
    assert last.twist.linear.x > 0.0


@pytest.mark.ros
def test_bad_startup_parameters_exit_2_with_one_line(procs):
    """An invalid configuration stops the node at start with a clear message, no traceback."""
    assert 'min_length_m' in procs.start_error('smoother_node', '-p', 'min_length_m:=50.0', '-p',
                                              'max_length_m:=10.0')


@pytest.mark.ros
@pytest.mark.parametrize('exe', ['smoother_node', 'plant_node'])
@pytest.mark.parametrize(('content', 'words'), [('- a\n- b\n', 'mapping of node sections'),
                                                (None, 'no such params file')])
def test_a_params_file_rcl_cannot_parse_is_one_line(procs, tmp_path, exe, content, words):
    """Walkthrough finding: a params file that is a YAML list, or missing, made rclpy.init raise
    an RCLError traceback (rcl reads the file first); the package's loader now names it, exit 2,
    one line and nothing from rcl."""
    path = tmp_path / 'p.yaml'
    if content is not None:
        path.write_text(content)
    text = procs.start_error(exe, '--params-file', str(path))
    assert words in text
    assert str(path) in text
    assert len(text.strip().splitlines()) == 1


@pytest.mark.ros
def test_estop_from_a_best_effort_volatile_publisher_is_heard(ros, procs):
    """Any e-stop publisher matches, whatever its QoS (review finding: a reliable transient-local
    subscription alone ignores best-effort publishers)."""
    h = Harness(ros, procs, {})
    any_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
    estop = ros.node.create_publisher(Bool, 'estop', any_qos)
    ros.wait_matched(estop)
    h.send(0.5, 1.5)
    before = len(h.out)

    def stopped():
        estop.publish(Bool(data=True))  # best effort: repeat until it lands
        return any(h.x(m) == 0.0 for m in h.out[before:])

    ros.spin_until(stopped, 3.0, 'a zero output after a best-effort e-stop')
    assert h.proc.poll() is None  # it failed in CI when the node had died (test below)
    assert h.engine_value('latched') == 'true' or h.x(h.out[-1]) == 0.0


@pytest.mark.ros
def test_an_unreadable_estop_message_engages_it(ros, procs):
    """Fail safe (review finding: it was dropped without a word): a message on estop that is
    not little-endian CDR zeroes and latches the output, with an ERROR line."""
    h = Harness(ros, procs, {})
    h.send(0.5, 1.5)
    assert h.x(h.out[-1]) > 0.05
    before = len(h.out)

    def stopped():
        h.estop.publish(b'\x00\x00\x00\x00\x00')  # big-endian CDR: not ours to read
        h.ros.spin_for(0.05)
        return any(h.x(m) == 0.0 for m in h.out[before:])

    ros.spin_until(stopped, 5.0, 'a zero output after an unreadable e-stop')
    assert 'unreadable e-stop message' in procs.log('smoother')
    h.send(0.5, 0.5)
    assert h.x(h.out[-1]) == 0.0  # latched


@pytest.mark.ros
def test_an_estop_latched_before_the_node_starts_holds_it_at_zero(ros, procs):
    """A transient-local e-stop engaged before smoother_node starts is the first thing it hears:
    it never moves on commands (the e-stop topic's latched state reaches a late joiner)."""
    estop = ros.node.create_publisher(Bool, 'estop', ESTOP)
    estop.publish(Bool(data=True))
    procs.start('smoother_node', *ros_args(BASE), name='smoother')
    out = []
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    ros.wait_matched(cmd)
    ros.spin_until(lambda: 'e-stop: output zeroed' in procs.log('smoother'), 10.0,
                   'the latched e-stop to be heard')
    m = Twist()
    m.linear.x = 0.5
    for _ in range(100):
        cmd.publish(m)
        ros.spin_for(0.02)
    assert len(out) > 50
    assert all(o.linear.x == 0.0 for o in out)


@pytest.mark.ros
def test_estop_publishers_coming_and_going_never_end_the_node(ros, procs):
    """Best-effort e-stop publishers appear and vanish beside a latched one, so the adaptive
    subscription is destroyed and made again each time, while QoS events may still be queued
    for it: the node stays up and still obeys the e-stop (it once died with InvalidHandle)."""
    h = Harness(ros, procs, {})
    any_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
    for _ in range(15):
        pub = ros.node.create_publisher(Bool, 'estop', any_qos)
        ros.wait_matched(pub)
        ros.spin_for(0.1)
        ros.node.destroy_publisher(pub)
        ros.spin_for(0.1)
    assert h.proc.poll() is None, procs.log('smoother')
    h.send(0.5, 1.0)
    before = len(h.out)
    h.estop.publish(Bool(data=True))
    ros.spin_until(lambda: any(h.x(m) == 0.0 for m in h.out[before:]), 10.0, 'a zero output')
    assert h.proc.poll() is None


@pytest.mark.ros
def test_tuning_measured_set_live_subscribes_to_joint_states(ros, procs):
    """Review finding: ``tuning: measured`` set at run time was accepted, but joint_states (the
    swing it estimates from) was subscribed only at configure: the estimate never got a sample."""
    procs.start('smoother_node', name='smoother')
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(lambda: client.services_are_ready(), 10.0, 'parameter services')
    assert ros.node.count_subscribers('joint_states') == 0
    fut = client.set_parameters([Parameter('tuning', value='measured')])
    ros.spin_until(fut.done, 10.0, 'set_parameters')
    assert fut.result().results[0].successful
    ros.spin_until(lambda: ros.node.count_subscribers('joint_states') == 1, 10.0,
                   'the joint_states subscription')


@pytest.mark.ros
def test_use_sim_time_follows_the_same_section_rules(ros, procs, tmp_path):
    """Review finding: under ``__ns:=/crane1`` a bare ``smoother:`` section set the tuning (the
    package's rule) but not use_sim_time (rcl's rule: a bare name is the root namespace's), so
    the node ran a config half applied.  One rule now sets both."""
    params = tmp_path / 'p.yaml'
    params.write_text('smoother:\n  ros__parameters:\n    use_sim_time: true\n    shaper: "zv"\n')
    procs.start('smoother_node', '--params-file', str(params), '-r', '__ns:=/crane1',
                name='smoother')
    client = AsyncParameterClient(ros.node, '/crane1/smoother')
    ros.spin_until(lambda: client.services_are_ready(), 10.0, 'parameter services')
    fut = client.get_parameters(['use_sim_time', 'shaper'])
    ros.spin_until(fut.done, 10.0, 'get_parameters')
    sim, shaper = fut.result().values
    assert (sim.bool_value, shaper.string_value) == (True, 'zv')
