r"""Commissioning from recorded bags: the swing's frequency law, damping and rigging offset.

What is read, as a stream (docs/theory.md 7):

* the **swing**: a sensor_msgs/JointState joint (default ``/joint_states``, ``swing_x`` for
  ``linear.x``, ``swing_y`` for ``linear.y``, ``swing_tangential`` or ``tip_deflection`` for
  ``angular.z``; a tank's ``wall_elevation_x``/``_y``: what plant_node publishes and a
  hook-angle sensor driver should), a
  std_msgs/Float64 angle [rad], or a sensor_msgs/Imu on the hook, whose angular velocity about the
  axis normal to the swing plane (y for ``linear.x``, x for ``linear.y``, z for ``angular.z``) is
  used: the rate of a damped oscillation has the angle's frequency and damping;
* the **cable length**: std_msgs/Float64 (default ``/cable_length``), optional;
* the **drive command**: geometry_msgs/Twist or TwistStamped (default ``/cmd_vel_smoothed``, else
  ``/cmd_vel``), which tells when the swing is free.

**Free-swing segments** are the stretches where every axis of the drive command holds still (at
rest after a stop, or in steady travel) for at least ``MIN_SEGMENT_S``, starting ``SETTLE_S``
after the last change, with the cable length steady.  Each is fitted with a damped sinusoid plus a
constant, then with a second damped mode above the first when one is present
(:mod:`vib_smoother_ros.shaping.modefit`); a pendulum's fitted frequency is corrected for its
amplitude, :math:`\omega_0 = \omega(1 + (a^2 + b^2)/16)`, a and b the semi-axes of its orbit
(b = 0 in one plane; docs/theory.md 5.1).  A pendulum swinging in both planes (``swing_x`` and
``swing_y`` in the JointState) is made planar first: its orbit precesses (:func:`unprecessed`),
and one plane's angle alone read up to 1 % fast.

**Across segments**: with cable lengths, the pendulum law :math:`\omega_n^2 = g/(L + \delta)`
gives the rigging offset :math:`\delta` as the weighted mean of :math:`g/\omega_i^2 - L_i`.  At one
length the law is assumed, not checked (a note says so), unless the swing is faster than a
pendulum of that length allows (:math:`\delta < -` ``ONE_LENGTH_SLACK_M``): then the frequency is
reported, and the note says the tuning will not follow the cable.  A second mode present in most
segments is a double pendulum, whose rigging length and mass ratio follow in closed form from both
frequencies and the hook cable.
Without lengths (links, quadrotors) the frequency is reported directly.
"""

from __future__ import annotations

import math
import struct
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from numba import njit
from scipy.signal import lfilter

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, bag_topics, iter_messages, within_gap
from vib_smoother_ros.messages import PLANT_CABLE_LENGTH
from vib_smoother_ros.plants.metrics import move_metrics
from vib_smoother_ros.shaping.modefit import fit_free_swing, fitted
from vib_smoother_ros.shaping.tuning import double_pendulum_hz
from vib_smoother_ros.types import AXES, MAX_GAP_S, NS_PER_S, G

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from pathlib import Path

    from vib_smoother_ros.types import FloatArray

DEFAULT_LENGTH_TOPIC: Final = '/cable_length'  # read when the bag has it (and no plant's)
SETTLE_S: Final = 0.25  # after a command change, the drives settle (5 x a 0.05 s velocity loop)
MIN_SEGMENT_S: Final = 4.0  # shortest stretch of steady command worth fitting [s]
LENGTH_STEADY_M: Final = 0.05  # the cable may wander this much (+0.5 %) within a segment
DISTINCT_LENGTHS_M: Final = 0.2  # lengths this far apart count as different
ONE_LENGTH_SLACK_M: Final = 0.05  # at one length, an offset down to -this is a pendulum's [m]
DEFAULT_JOINTS: Final = {'linear.x': ('swing_x', 'wall_elevation_x'),
                         'linear.y': ('swing_y', 'wall_elevation_y'),
                         'angular.z': ('swing_tangential', 'tip_deflection')}
INPUT_LAGS_S: Final = (0.0, 0.1, 0.3, 1.0, 3.0)  # candidate lags of the drive or vehicle [s]
HOIST_STILL_MPS: Final = 0.02  # a cable rate below this is noise: no pumping in the rating model
IMU_COMPONENT: Final = {'linear.x': 1, 'linear.y': 0, 'angular.z': 2}
CROSS_JOINT: Final = {'swing_x': 'swing_y', 'swing_y': 'swing_x'}  # a spherical pendulum's planes


class IdentifyError(BagError):
    """The bags cannot be identified as asked (one line: what is missing)."""


@dataclass(frozen=True, slots=True)
class Segment:
    """One free-swing fit.  Times from the start of its bag [s]; frequencies undamped [Hz]."""

    bag: str
    t_start_s: float
    t_end_s: float
    cable_length_m: float | None
    frequency_hz: float
    frequency_sd_hz: float
    damping_ratio: float
    damping_sd: float
    amplitude: float
    second_frequency_hz: float | None = None
    second_damping_ratio: float | None = None


@dataclass(slots=True)
class Identification:
    """What identify found (JSON keys of ``vib-smoother identify --json``)."""

    tuning: str
    frequency_hz: float
    damping_ratio: float
    rigging_offset_m: float | None
    median_length_m: float | None
    segments: list[Segment]
    second_frequency_hz: float | None = None
    second_length_m: float | None = None
    mass_ratio: float | None = None
    rigging_offset_sd_m: float | None = None
    rating: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    """What the identification assumes or leaves out, in words (one cable length)."""
    traces: list[tuple[FloatArray, FloatArray, FloatArray]] = field(default_factory=list,
                                                                     repr=False)
    """Per segment: time from its start [s], the measured swing and the fit (for plots)."""

    def as_json(self) -> dict[str, Any]:
        """JSON-ready dict (without the traces)."""
        out = {k: v for k, v in asdict(self).items() if k != 'traces'}
        out['segments'] = [asdict(s) for s in self.segments]
        return out

    def frequency_at(self, length_m: float | None) -> float:
        """The identified first-mode frequency at a cable length [Hz] (the law, if any)."""
        if length_m is None:
            return self.frequency_hz
        if self.tuning == 'pendulum':
            return math.sqrt(G / (length_m + (self.rigging_offset_m or 0.0))) / (2 * math.pi)
        if self.tuning == 'double_pendulum':
            return double_pendulum_hz(hook_length_m=length_m,
                                      rigging_length_m=self.second_length_m or 0.0,
                                      mass_ratio=self.mass_ratio or 0.0)[0]
        return self.frequency_hz

    def params(self) -> dict[str, Any]:
        """The ``smoother:`` parameters this identification sets (as they apply)."""
        p: dict[str, Any] = {'tuning': self.tuning,
                             'damping_ratio': round(max(self.damping_ratio, 0.0), 6)}
        if self.tuning == 'pendulum':
            p['rigging_offset_m'] = round(max(self.rigging_offset_m or 0.0, 0.0), 6)
        elif self.tuning == 'double_pendulum':
            p.update(rigging_offset_m=0.0, second_length_m=round(self.second_length_m or 0.0, 6),
                     mass_ratio=round(self.mass_ratio or 0.0, 6))
        else:
            p['frequency_hz'] = round(self.frequency_hz, 6)
        return p


@dataclass
class _Signals:
    t_swing: list[float] = field(default_factory=list)
    swing: list[float] = field(default_factory=list)
    t_length: list[float] = field(default_factory=list)
    length: list[float] = field(default_factory=list)
    t_command: list[float] = field(default_factory=list)
    command: list[tuple[float, ...]] = field(default_factory=list)
    t_operator: list[float] = field(default_factory=list)
    operator: list[tuple[float, ...]] = field(default_factory=list)
    angle: str | None = None  # 'angle' or 'rate' when the swing is a pendulum angle [rad(/s)]
    cross: list[float] = field(default_factory=list)  # the other plane's swing angle, at t_swing


def read_signals(bag: str | Path, *, swing_topic: str, swing_joint: str | None,
                 length_topic: str | None, command_topic: str | None, axis: str,
                 max_gap_s: float = MAX_GAP_S) -> _Signals:
    """Stream one bag's swing, length, drive and operator commands into arrays.

    ``length_topic`` None reads the cable of the plant of an offline replay
    (``/plant/cable_length``) if the bag has it, the swing in it being that plant's, else
    ``/cable_length`` if the bag has it (a machine without a cable has none); a named one must
    be there.  (A replayed bag keeps the recorded lengths beside the plant's, which may differ:
    the plant hoists within the config's limits, and after identify read the recorded ones it
    gave a rigging offset of 1.28 m for 0.6.)  A gap between messages longer than ``max_gap_s``
    [s] is refused (the rating's grid spans the recording: a wild stamp 10^7 s on asked for
    gigabytes).

    Raises
    ------
    IdentifyError
        When the swing topic is missing, of an unsupported type, or lacks the joint; when a named
        length or command topic is missing, or the length topic is not std_msgs/Float64.
    BagError
        For a gap longer than ``max_gap_s``.
    """
    topics = bag_topics(bag)
    if length_topic is None:
        length_topic = (PLANT_CABLE_LENGTH if PLANT_CABLE_LENGTH in topics
                        else DEFAULT_LENGTH_TOPIC)
    elif length_topic not in topics:
        raise IdentifyError(f'{bag}: no length topic {length_topic} (has {", ".join(topics)})')
    if length_topic in topics and topics[length_topic] != codec.FLOAT64:
        raise IdentifyError(f'{bag}: {length_topic} is {topics[length_topic]}; a cable length '
                            f'is {codec.FLOAT64}')
    if swing_topic not in topics:
        raise IdentifyError(f'{bag}: no swing topic {swing_topic} (has {", ".join(topics)}); '
                            'name it with --swing-topic TOPIC[:JOINT]')
    swing_type = topics[swing_topic]
    if swing_type not in (codec.JOINT_STATE, codec.FLOAT64, codec.IMU):
        raise IdentifyError(f'{bag}: {swing_topic} is {swing_type}; identify reads '
                            'sensor_msgs/JointState, std_msgs/Float64 or sensor_msgs/Imu')
    if command_topic is None:
        command_topic = next((t for t in ('/cmd_vel_smoothed', '/cmd_vel') if t in topics), None)
    if command_topic is not None and command_topic not in topics:
        raise IdentifyError(f'{bag}: no command topic {command_topic}')
    for topic in (command_topic, '/cmd_vel'):
        if topic in topics and topics[topic] not in (codec.TWIST, codec.TWIST_STAMPED):
            raise IdentifyError(f'{bag}: {topic} is {topics[topic]}; a command is '
                                f'{codec.TWIST} or {codec.TWIST_STAMPED}')
    sig = _Signals(angle='rate' if swing_type == codec.IMU else 'angle')

    def imu_rate(data: bytes) -> float:
        return codec.read_imu_angular_velocity(data)[1][IMU_COMPONENT[axis]]

    swing = {codec.JOINT_STATE: _JointReader(str(bag), swing_joint, axis, sig).read,
             codec.FLOAT64: codec.read_float64, codec.IMU: imu_rate}[swing_type]
    # per topic, where its samples go: (times, values, decoder); one topic may feed two
    sinks: dict[str, list[tuple[list[float], list[Any], Callable[[bytes], Any]]]] = {}
    for topic, times, values, decode in (
            (swing_topic, sig.t_swing, sig.swing, swing),
            (length_topic, sig.t_length, sig.length, codec.read_float64),
            (command_topic, sig.t_command, sig.command,
             codec.twist_reader(topics.get(command_topic))),
            ('/cmd_vel', sig.t_operator, sig.operator,
             codec.twist_reader(topics.get('/cmd_vel')))):
        if topic in topics:
            sinks.setdefault(topic, []).append((times, values, decode))
    t0: int | None = None
    for m in within_gap(bag, iter_messages(bag, list(sinks)), max_gap_s):
        t0 = m.stamp_ns if t0 is None else t0
        t = (m.stamp_ns - t0) / NS_PER_S
        try:
            for times, values, decode in sinks[m.topic]:
                values.append(decode(m.data))
                times.append(t)
        except codec.DecodeError as err:
            raise IdentifyError(f'{bag}: a damaged {m.topic} message at {t:.3f} s ({err})'
                                ) from None
    if len(sig.swing) < 10:
        raise IdentifyError(f'{bag}: {swing_topic} has {len(sig.swing)} sample(s); identify '
                            'needs a recording of free swing')
    bad = [t for t, v in zip(sig.t_swing, sig.swing, strict=True) if not math.isfinite(v)]
    if bad:
        raise IdentifyError(f'{bag}: {swing_topic} has {len(bad)} non-finite sample(s), the first '
                            f'at {bad[0]:.3f} s; identify needs a recording without them')
    if not sig.command:
        raise IdentifyError(f'{bag}: no drive command (/cmd_vel_smoothed or /cmd_vel) to tell '
                            'free swing from forced motion; name it with --command-topic')
    return sig


class _JointReader:
    """One joint's position from JointState bytes, and into ``sig.cross`` the other plane's
    pendulum angle when the joint is one of a pair (``CROSS_JOINT``; NaN without it).  The layout
    is learnt from a full decode and reused while the bytes before the positions are the same
    (every message of a recording, usually), so a long bag is not decoded name by name."""

    def __init__(self, bag: str, joint: str | None, axis: str, sig: _Signals) -> None:
        self.bag, self.joint, self.axis, self.sig = bag, joint, axis, sig
        self.prefix = b''
        self.offset = -1
        self.cross_offset = -1  # of the other plane's angle; -1: none

    def read(self, data: bytes) -> float:
        start = 12  # after the encapsulation and the stamp: the frame id, names, positions
        if self.offset > 0 and data[start:start + len(self.prefix)] == self.prefix:
            value = float(struct.unpack_from('<d', data, self.offset)[0])
            self._read_cross(data)
            return value
        _, names, pos, _ = codec.read_joint_state(data)
        index = self._index(names)
        if index >= len(pos):
            raise IdentifyError(f'{self.bag}: the JointState names {names[index]} but carries '
                                f'only {len(pos)} position(s)')
        self.joint = names[index]
        self.sig.angle = 'angle' if self.joint.startswith('swing') else None
        cross = CROSS_JOINT.get(self.joint)
        cross_index = names.index(cross) if cross in names else len(pos)
        # the positions sequence: its count (uint32) then doubles aligned to 8 from byte 4
        end = codec.joint_state_positions_offset(data)
        self.prefix, self.offset = data[start:end], end + 8 * index
        self.cross_offset = end + 8 * cross_index if cross_index < len(pos) else -1
        self._read_cross(data)
        return float(pos[index])

    def _read_cross(self, data: bytes) -> None:
        """For a pendulum angle, the other plane's into ``sig.cross`` (NaN without one)."""
        if self.sig.angle == 'angle':
            self.sig.cross.append(float(struct.unpack_from('<d', data, self.cross_offset)[0])
                                  if self.cross_offset > 0 else math.nan)

    def _index(self, names: list[str]) -> int:
        choices = (self.joint,) if self.joint else DEFAULT_JOINTS.get(self.axis, ())
        for c in choices:
            if c in names:
                return names.index(c)
        wanted = ' or '.join(choices) or f'known to swing with {self.axis}'
        raise IdentifyError(f'{self.bag}: the swing JointState has no joint {wanted} (has '
                            f'{", ".join(names)}); name it with --swing-topic TOPIC:JOINT')


def free_segments(t_command: FloatArray, command: FloatArray, t_end: float
                  ) -> list[tuple[float, float]]:
    """Stretches [start, end] of at least ``MIN_SEGMENT_S`` where the drive command held still,
    starting ``SETTLE_S`` after its last change."""
    change = np.flatnonzero(np.any(np.abs(np.diff(command, axis=0)) > 1e-9, axis=1)) + 1
    starts = np.r_[0, change]
    ends = np.r_[t_command[change] if change.size else [], t_end]
    out = []
    for k, i in enumerate(starts):
        a = t_command[i] + SETTLE_S
        b = float(ends[k])
        if b - a >= MIN_SEGMENT_S:
            out.append((float(a), b))
    return out


def identify(bags: Sequence[str | Path], *, swing_topic: str = '/joint_states',
             swing_joint: str | None = None, length_topic: str | None = None,
             command_topic: str | None = None, axis: str = 'linear.x',
             max_gap_s: float = MAX_GAP_S, progress: Callable[[float], None] | None = None
             ) -> Identification:
    """Identify the swing of one axis from the bags (module docstring).

    Raises
    ------
    IdentifyError
        For a bag without the topics, too short, or without free swing (names what is missing).
    """
    if axis not in AXES:
        raise IdentifyError(f'unknown axis {axis!r}; valid: {", ".join(AXES)}')
    segments: list[Segment] = []
    traces: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    signals = []
    for k, bag in enumerate(bags):
        sig = read_signals(bag, swing_topic=swing_topic, swing_joint=swing_joint,
                           length_topic=length_topic, command_topic=command_topic, axis=axis,
                           max_gap_s=max_gap_s)
        signals.append((str(bag), sig))
        segments += _bag_segments(str(bag), sig, traces)
        if progress is not None:
            progress((k + 1) / len(bags))
    if not segments:
        raise IdentifyError(f'no free swing found in {", ".join(map(str, bags))}: identify needs '
                            f'stretches of at least {MIN_SEGMENT_S:g} s with the drive command '
                            'steady and a visible swing (stop after a move and let it swing)')
    result = _combine(segments)
    result.traces = traces
    for bag, sig in signals:
        result.rating += rate_tuning(result, bag, sig, AXES.index(axis))
    return result


def _bag_segments(bag: str, sig: _Signals, traces: list[tuple[FloatArray, FloatArray, FloatArray]]
                  ) -> list[Segment]:
    ts, sw, cr = np.asarray(sig.t_swing), np.asarray(sig.swing), np.asarray(sig.cross)
    tl, ln = np.asarray(sig.t_length), np.asarray(sig.length)
    out = []
    for a, b in free_segments(np.asarray(sig.t_command), np.asarray(sig.command), ts[-1]):
        sel = (ts >= a) & (ts <= b)
        if sel.sum() < 20:
            continue
        length = None
        if ln.size:
            inside = ln[(tl >= a) & (tl <= b)]
            if inside.size:
                length = float(np.median(inside))
                spread = np.percentile(inside, 95) - np.percentile(inside, 5)
                if spread > LENGTH_STEADY_M + 0.005 * length:
                    continue  # the hoist moved: not one pendulum
        y, areal = sw[sel], 0.0
        if cr.size and np.isfinite(cr[sel]).all():  # a swing in both planes precesses
            y, areal = unprecessed(ts[sel], sw[sel], cr[sel])
        fit = fit_free_swing(ts[sel], y)
        if fit is None:
            continue
        t_seg = ts[sel] - ts[sel][0]
        traces.append((t_seg, y, fitted(t_seg, y, fit)))
        if sig.angle is not None:  # a pendulum's period grows with its amplitude: undo that
            w = 2 * math.pi * fit['frequency_hz']
            theta = fit['mid_amplitude'] / (w if sig.angle == 'rate' else 1.0)
            minor = areal / (theta * w) if theta > 0.0 else 0.0
            fit['frequency_hz'] *= 1.0 + (theta * theta + minor * minor) / 16.0
        out.append(Segment(bag, a, b, length, fit['frequency_hz'], fit['frequency_sd_hz'],
                           fit['damping_ratio'], fit['damping_sd'], fit['amplitude'],
                           fit.get('second_frequency_hz'), fit.get('second_damping_ratio')))
    return out


def unprecessed(t: FloatArray, x: FloatArray, y: FloatArray) -> tuple[FloatArray, float]:
    r"""A spherical pendulum's swing in both planes as one planar swing (docs/theory.md 5.1).

    At small amplitude the orbit of :math:`z = \theta_x + i\theta_y` [rad] is an ellipse, of
    semi-axes a and b, that precesses at :math:`\Omega = \tfrac38 h` in the sense of the orbit,
    where :math:`h = \overline{\theta_x\dot\theta_y - \theta_y\dot\theta_x} = ab\,\omega`
    [rad²/s] is the areal rate (Landau and Lifshitz, *Mechanics*, §32, problem 1).  One plane's
    angle then beats at :math:`\omega \pm \Omega`: a 0.15 rad circular swing read 0.6 % fast.
    Turned back by :math:`\Omega t` and onto the ellipse's major axis, the swing is planar at ω.

    Returns the major-axis angle [rad] at ``t`` [s] and |h| [rad²/s], from which the minor
    semi-axis is b = |h|/(aω).
    """
    areal = float(np.mean(x * np.gradient(y, t) - y * np.gradient(x, t)))
    z = (x + 1j * y) * np.exp(-0.375j * areal * (t - t[0]))
    major = 0.5 * np.angle(np.mean(z * z))
    return (z * np.exp(-1j * major)).real, abs(areal)


def _combine(segments: list[Segment]) -> Identification:
    """The law across segments (module docstring)."""
    f = np.array([s.frequency_hz for s in segments])
    f_sd = np.array([max(s.frequency_sd_hz, 1e-9) for s in segments])
    zeta = float(np.median([s.damping_ratio for s in segments]))
    lengths = [s.cable_length_m for s in segments]
    with_second = [s for s in segments if s.second_frequency_hz is not None]
    known = all(x is not None for x in lengths)
    if known and len(with_second) * 2 > len(segments):
        return _double_pendulum(segments, with_second, zeta)
    if known:
        ell = np.array(lengths, dtype=np.float64)
        median_length = float(np.median(ell))
        w = 2 * math.pi * f
        offset_i = G / w**2 - ell
        var = (2 * G / w**3 * 2 * math.pi * f_sd) ** 2 + 1e-6
        weights = 1.0 / var
        offset = float((weights * offset_i).sum() / weights.sum())
        sd = float(math.sqrt(1.0 / weights.sum()))
        one = f'one cable length recorded ({median_length:.3f} m)'
        if ell.max() - ell.min() >= DISTINCT_LENGTHS_M or offset >= -ONE_LENGTH_SLACK_M:
            notes = [] if ell.max() - ell.min() >= DISTINCT_LENGTHS_M else [
                f'{one}: the rigging offset assumes the pendulum law; record moves at a second '
                'length to check it']
            return Identification('pendulum', math.sqrt(G / (median_length + offset)) /
                                  (2 * math.pi), zeta, offset, median_length, segments,
                                  rigging_offset_sd_m=sd, notes=notes)
        return Identification('frequency', _weighted(f, f_sd), zeta, None, median_length,
                              segments, notes=[
                                  f'{one}, and the swing is faster than a pendulum of that '
                                  f'length (offset {offset:.3f} m): tuning frequency, which does '
                                  'not follow the cable length'])
    second = (float(np.median([s.second_frequency_hz for s in with_second]))
              if len(with_second) * 2 > len(segments) else None)
    return Identification('frequency', _weighted(f, f_sd), zeta, None, None, segments,
                          second_frequency_hz=second)


def _weighted(x: FloatArray, sd: FloatArray) -> float:
    w = 1.0 / sd**2
    return float((w * x).sum() / w.sum())


def _double_pendulum(segments: list[Segment], with_second: list[Segment], zeta: float
                     ) -> Identification:
    r"""Hook cable :math:`l_1` (measured), both modes: :math:`S = \omega_1^2 + \omega_2^2`,
    :math:`P = \omega_1^2\omega_2^2` give :math:`l_2 = gS/P - l_1` and
    :math:`R = Pl_1l_2/g^2 - 1` (docs/theory.md 5.2, 7)."""
    l2s, rs = [], []
    for s in with_second:
        w1, w2 = 2 * math.pi * s.frequency_hz, 2 * math.pi * (s.second_frequency_hz or 0.0)
        l1 = float(s.cable_length_m or 0.0)
        ssum, prod = w1 * w1 + w2 * w2, (w1 * w2) ** 2
        l2 = G * ssum / prod - l1
        l2s.append(l2)
        rs.append(prod * l1 * l2 / G**2 - 1.0)
    median_length = float(np.median([s.cable_length_m for s in segments]))
    l2, r = float(np.median(l2s)), float(np.median(rs))
    f1, f2 = double_pendulum_hz(hook_length_m=median_length, rigging_length_m=l2, mass_ratio=r)
    return Identification('double_pendulum', f1, zeta, None, median_length, segments,
                          second_frequency_hz=f2, second_length_m=l2, mass_ratio=r)


def model_swing(t: FloatArray, velocity: FloatArray, frequency_hz: FloatArray,
                damping_ratio: float, gain: FloatArray, pumping: FloatArray | None = None
                ) -> FloatArray:
    r"""Swing of the identified linear mode driven by a held velocity, its frequency following
    the cable: :math:`\ddot\theta + (2\zeta\omega + p)\dot\theta + \omega^2\theta = -k\dot v`.
    Each velocity step :math:`\Delta v` kicks :math:`\dot\theta` by :math:`-k\Delta v`;
    between samples the state evolves exactly (matrix exponential at that sample's frequency).
    For a pendulum :math:`k = \omega^2/g = 1/\ell`, and a hoist pumps the swing with
    :math:`p = 2\dot\ell/\ell` (from :math:`\tfrac{d}{dt}(\ell^2\dot\theta) = -g\ell\theta
    - \ell a`, docs/theory.md 7): hauling in grows the angle as :math:`\ell^{-3/4}`."""
    dt = np.diff(t, append=t[-1])
    pump = np.zeros(t.size) if pumping is None else pumping
    # one transition matrix per distinct (frequency, step, pumping), to the precision they matter
    keys = np.column_stack([np.round(frequency_hz, 5), np.round(dt, 9), np.round(pump, 4)])
    codes = np.zeros(t.size, dtype=np.int64)  # one integer per distinct row: sorts fast
    for column in keys.T:
        levels, index = np.unique(column, return_inverse=True)
        codes = codes * levels.size + index
    _, first, which = np.unique(codes, return_index=True, return_inverse=True)
    f, h, p = keys[first].T
    w = 2 * math.pi * f
    each = oscillator_transition(w, 2.0 * damping_ratio * w + p, h)[which]
    kicks = -gain * np.diff(velocity, prepend=0.0)
    return _propagate(np.ascontiguousarray(kicks, dtype=np.float64), each)


def oscillator_transition(w: FloatArray, c: FloatArray, h: FloatArray) -> FloatArray:
    r"""Row-major :math:`e^{Ah}` of :math:`A = [[0, 1], [-\omega^2, -c]]` per element, in closed
    form: with :math:`\alpha = -c/2` and :math:`\gamma^2 = c^2/4 - \omega^2`,
    :math:`e^{Ah} = e^{\alpha h}(\cosh(\gamma h)\,I + \tfrac{\sinh \gamma h}{\gamma}(A - \alpha I))`,
    with cos and sin for an oscillation (:math:`\gamma` imaginary) and :math:`h` for
    :math:`\sinh(\gamma h)/\gamma` at :math:`\gamma = 0`.  ``w`` [rad/s], ``c`` [1/s] and
    ``h`` [s] broadcast; returns (n, 4).  (scipy's expm, once per distinct row, took 20 of 23 s
    of a commissioning bag's identify on a busy machine: its BLAS calls stalled.)"""
    w, c, h = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (w, c, h)))
    alpha = -0.5 * c
    g2 = 0.25 * c * c - w * w
    gamma = np.sqrt(np.abs(g2))
    gh = gamma * h
    osc = g2 < 0.0
    cosh = np.where(osc, np.cos(gh), np.cosh(np.where(osc, 0.0, gh)))
    sinh = np.where(osc, np.sin(gh), np.sinh(np.where(osc, 0.0, gh)))
    s = np.where(gamma * h > 1e-12, sinh / np.where(gamma > 0.0, gamma, 1.0), h)
    e = np.exp(alpha * h)
    return np.stack([e * (cosh - alpha * s), e * s, -e * w * w * s,
                     e * (cosh + (-c - alpha) * s)], axis=-1).reshape(-1, 4)


@njit(cache=True)
def _propagate(kicks: FloatArray, transitions: FloatArray) -> FloatArray:
    """theta per sample: kick the rate, record the angle, step with that sample's transition
    matrix (row-major, 4 per sample); compiled, as a 1-hour record has 10^5-10^6 samples."""
    out = np.empty(kicks.size)
    th = om = 0.0
    for i in range(kicks.size):
        om += kicks[i]
        out[i] = th
        m = transitions[i]
        th, om = m[0] * th + m[1] * om, m[2] * th + m[3] * om
    return out


def hoist_rate(t: FloatArray, length: FloatArray) -> FloatArray:
    """The cable's rate [m/s] on a uniform grid: the difference of 1 s means, 1 s apart (1 cm of
    length noise leaves about 2 mm/s), zero below ``HOIST_STILL_MPS``."""
    dt = float(np.median(np.diff(t)))
    h = max(1, round(0.5 / dt))
    mean = np.convolve(np.pad(length, h, mode='edge'), np.full(2 * h + 1, 1.0 / (2 * h + 1)),
                       mode='valid')
    padded = np.pad(mean, h, mode='edge')
    rate = (padded[2 * h:] - padded[:-2 * h]) / (2 * h * dt)
    return np.where(np.abs(rate) < HOIST_STILL_MPS, 0.0, rate)


def _lagged(t: FloatArray, v: FloatArray, tau: float) -> FloatArray:
    """A held velocity through a first-order lag of time constant ``tau`` [s] (exact for the
    hold; 0: no lag), as the vehicle or drive follows its command."""
    if tau <= 0.0:
        return v
    a = float(np.exp(-float(np.median(np.diff(t))) / tau))
    return lfilter([1.0 - a], [1.0, -a], v, zi=[a * v[0]])[0]


def rate_tuning(ident: Identification, bag: str, sig: _Signals, axis: int
                ) -> list[dict[str, Any]]:
    r"""Per move of one bag: the residual swing the bag shows, and what the identified model
    predicts for the tuning in force -- driven by the recorded drive command, which is what the
    configured shaper made of the operator's.  The model's frequency follows the recorded cable
    length through the identified law; its input is the command through the first-order lag of
    ``INPUT_LAGS_S`` that fits best (a drive, a vehicle's velocity loop); its gain is a
    pendulum's :math:`\omega^2/g` times one factor fitted over the whole record.  Measurement
    and model pass the same zero-phase mean over a tenth of the shortest period before their
    residuals are taken, which keeps the sensor's noise out of the measured one.  Not rated
    from an IMU (a rate, not the angle the residuals are in)."""
    if not sig.operator or sig.angle == 'rate':
        return []
    tc = np.asarray(sig.t_command)
    vc = np.asarray(sig.command)[:, axis]
    ts, sw = np.asarray(sig.t_swing), np.asarray(sig.swing)
    steps = np.diff(tc)
    steps = steps[steps > 0.0]  # a stamp written twice is one sample (the later holds)
    if steps.size == 0 or tc[0] >= ts[-1]:
        return []  # one command sample: nothing to drive the model with
    # the command holds until the next sample (a drive plays it so), up to the swing's end; the
    # grid steps at the finer of the two recordings (a command logged only when it changes)
    step = min(float(np.median(steps)), float(np.median(np.diff(ts))))
    grid = np.arange(tc[0], ts[-1], step)
    v = vc[np.searchsorted(tc, grid, side='right') - 1]  # the held command on a uniform grid
    pumping = None
    if sig.length:
        ell = np.interp(grid, sig.t_length, sig.length)
        f = np.array([ident.frequency_at(float(x)) for x in ell])
    else:
        f = np.full(grid.size, ident.frequency_hz)
    gain = (2 * math.pi * f) ** 2 / G  # a pendulum's: 1 / its (equivalent) length
    if sig.length and ident.tuning in ('pendulum', 'double_pendulum'):
        pumping = 2.0 * hoist_rate(grid, ell) * gain
    meas = np.interp(grid, ts, sw)
    best = (math.inf, np.zeros(grid.size))
    for tau in INPUT_LAGS_S:  # the input lag that explains the record best (drive, vehicle)
        unit = model_swing(grid, _lagged(grid, v, tau), f, ident.damping_ratio, gain, pumping)
        c = float(unit @ meas / (unit @ unit)) if unit @ unit > 0 else 0.0
        rss = float(((c * unit - meas) ** 2).sum())
        if rss < best[0]:
            best = (rss, c * unit)
    # both through the same short zero-phase mean, so that the sensor's noise does not add its
    # peaks to the measured residual (a tenth of the shortest period: the swing keeps 98 %)
    width = 2 * max(0, round(1.0 / (20.0 * float(f.max()) * float(np.median(np.diff(grid)))))) + 1
    box = np.full(width, 1.0 / width)
    model = np.convolve(best[1], box, mode='same')
    meas = np.convolve(meas, box, mode='same')
    to = np.asarray(sig.t_operator)
    op = np.asarray(sig.operator)[:, axis]
    rows = []
    moves, running = _moves(to, op)
    starts = [s for s, _ in moves] + ([] if running is None else [running])
    for start, end in moves:
        nxt = next((s for s in starts if s > end), math.inf)
        sel = (grid >= start) & (grid < nxt)
        if sel.sum() < 3:
            continue
        m_meas = move_metrics(grid[sel], v[sel], grid[sel], meas[sel], operator_end_s=end)
        m_model = move_metrics(grid[sel], v[sel], grid[sel], model[sel], operator_end_s=end)
        if m_meas is None or m_model is None or m_meas.cut_short:
            continue  # (cut short by the next move: no residual to rate)
        rows.append({'bag': bag, 'move_start_s': start,
                     'measured_residual_rad': m_meas.residual_swing_rad,
                     'model_residual_rad': m_model.residual_swing_rad})
    return rows


def _moves(t: FloatArray, op: FloatArray) -> tuple[list[tuple[float, float]], float | None]:
    """The operator's moves (start, release) [s], each released at its first zero sample, and
    the start of a move still running at the end (None): it has no residual to rate, but it
    ends the window of the move before."""
    active = np.abs(op) > 1e-9
    edges = np.flatnonzero(np.diff(active.astype(int)))
    out: list[tuple[float, float]] = []
    start = float(t[0]) if active.size and active[0] else None  # a bag that starts moving
    for i in edges:
        if active[i + 1]:
            start = float(t[i + 1])
        elif start is not None:
            out.append((start, float(t[i + 1])))
            start = None
    return out, start
