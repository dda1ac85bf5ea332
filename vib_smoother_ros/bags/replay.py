"""Offline replay: a bag through the same engine and plant classes as the nodes, without DDS.

Node tick semantics: ticks at ``rate_hz`` from the bag's first message; before each tick every
input message stamped at or before it is applied in log order (``/cmd_vel``, ``/cable_length``,
``/cable_length_2``, ``/estop``), exactly as the node's callbacks would have run.  With a plant the
smoother's lengths come from the plant's simulated hoist, as they do live from plant_node's
``cable_length``; the plant starts at the bag's first recorded length.  Nothing reads a clock, so
two runs write byte-identical message data.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from vib_smoother_ros.bags.io import (
    BOOL,
    DIAGNOSTICS,
    FLOAT64,
    JOINT_STATE,
    POSE_STAMPED,
    TWIST,
    BagError,
    decode,
    float64_msg,
    msg_class,
    open_writer,
    read_messages,
    twist_msg,
)
from vib_smoother_ros.plants.registry import make_plant, plant_defaults
from vib_smoother_ros.plants.simulate import step
from vib_smoother_ros.shaping.config import SmootherConfig
from vib_smoother_ros.shaping.diagnostics import entries
from vib_smoother_ros.shaping.smoother import CommandSmoother

if TYPE_CHECKING:
    from vib_smoother_ros.bags.io import BagWriter, RawMessage
    from vib_smoother_ros.plants.base import Plant

_NS = 1_000_000_000
INPUTS = {'/cmd_vel': TWIST, '/cable_length': FLOAT64, '/cable_length_2': FLOAT64,
          '/estop': BOOL}


def load_section(path: str | Path, section: str) -> dict[str, Any]:
    """The ``ros__parameters`` of one node in a ROS params file ({} when absent)."""
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise BagError(f'{path}: {err}'.splitlines()[0]) from None
    params = (data.get(section) or {}).get('ros__parameters') or {}
    if not isinstance(params, dict):
        raise BagError(f'{path}: {section}.ros__parameters must be a mapping')
    return params


@dataclass(frozen=True, slots=True)
class ReplaySummary:
    """What a replay did."""

    ticks: int
    inputs: int
    written: int
    duration_s: float


def _stamp(ns: int) -> Any:
    sec, nsec = divmod(ns, _NS)
    return msg_class('std_msgs/msg/Header')(
        stamp=msg_class('builtin_interfaces/msg/Time')(sec=sec, nanosec=nsec), frame_id='world')


def _diag_msg(smoother: CommandSmoother, ns: int) -> Any:
    status = msg_class('diagnostic_msgs/msg/DiagnosticStatus')
    kv = msg_class('diagnostic_msgs/msg/KeyValue')
    return msg_class(DIAGNOSTICS)(header=_stamp(ns), status=[
        status(level=e.level, name=e.name, message=e.message, hardware_id='vib_smoother',
               values=[kv(key=k, value=v) for k, v in e.values.items()])
        for e in entries(smoother.status(), 'smoother')])


def _plant_msgs(w: BagWriter, plant: Plant, x: np.ndarray, ns: int) -> float | None:
    out = plant.outputs(x)
    w.write('/joint_states', JOINT_STATE, ns, msg_class(JOINT_STATE)(
        header=_stamp(ns), name=list(out), position=np.array(list(out.values()), dtype=float),
        velocity=np.zeros(0), effort=np.zeros(0)))
    if 'payload_x' in out:
        pos = msg_class('geometry_msgs/msg/Point')(x=float(out['payload_x']), y=float(
            out.get('payload_y', 0.0)), z=float(out.get('payload_z', 0.0)))
        quat = msg_class('geometry_msgs/msg/Quaternion')(x=0.0, y=0.0, z=0.0, w=1.0)
        w.write('/payload_pose', POSE_STAMPED, ns, msg_class(POSE_STAMPED)(
            header=_stamp(ns), pose=msg_class('geometry_msgs/msg/Pose')(position=pos,
                                                                        orientation=quat)))
    length = out.get('cable_length')
    if length is not None:
        w.write('/plant/cable_length', FLOAT64, ns, float64_msg(length))
    return length


def replay(in_bag: str | Path, params_file: str | Path, out_bag: str | Path, *,
           plant_model: str | None = None, settle_s: float = 5.0, progress: bool = True
           ) -> ReplaySummary:
    """Replay ``in_bag`` through the smoother (and plant) configured by ``params_file``.

    Raises
    ------
    BagError
        Unreadable bag, no ``/cmd_vel`` in it, or an unknown message type.
    vib_smoother_ros.shaping.config.ConfigError
        Invalid smoother parameters in the params file.
    """
    msgs = [m for m in read_messages(in_bag) if m.topic in INPUTS]
    if not any(m.topic == '/cmd_vel' for m in msgs):
        raise BagError(f'{in_bag}: no /cmd_vel messages to replay')
    for m in msgs:
        if m.msgtype != INPUTS[m.topic]:
            raise BagError(f'{in_bag}: {m.topic} has type {m.msgtype}, expected {INPUTS[m.topic]}')
    values = {k: (tuple(v) if isinstance(v, list) else v)
              for k, v in load_section(params_file, 'smoother').items() if k != 'use_stamped'}
    first_len = next((decode(m).data for m in msgs if m.topic == '/cable_length'), None)
    plant = None
    if plant_model is not None:
        section = load_section(params_file, 'plant')  # a section for another plant is ignored
        known = plant_defaults(plant_model) if section.get('model') == plant_model else {}
        pp = {k: v for k, v in section.items() if k in known}
        if first_len is not None and 'cable_length_m' in plant_defaults(plant_model):
            pp['cable_length_m'] = float(first_len)
        plant = make_plant(plant_model, pp)
    if first_len is not None:
        values['cable_length_m'] = float(first_len)
    smoother = CommandSmoother(SmootherConfig.from_mapping(values))
    rate = smoother.config.rate_hz
    tick_ns = round(_NS / rate)
    t0 = msgs[0].stamp_ns
    kernel_s = max((smoother.config.design(s, smoother.config.max_length_m).duration_s
                    for s in smoother.config.axis_shapers), default=0.0)
    end = msgs[-1].stamp_ns + round((kernel_s + settle_s) * _NS)
    n_ticks = (end - t0) // tick_ns + 1
    x = plant.initial_state() if plant is not None else None
    i = 0
    report_every = max(1, n_ticks // 20)
    show = progress and (end - t0) > 120 * _NS
    with open_writer(out_bag) as w:
        w.set_metadata('vib_smoother.replay_of', str(in_bag))
        for k in range(n_ticks):
            now = t0 + k * tick_ns
            while i < len(msgs) and msgs[i].stamp_ns <= now:
                _apply(smoother, msgs[i], use_lengths=plant is None)
                w.write_raw(msgs[i].topic, msgs[i].msgtype, msgs[i].stamp_ns, msgs[i].data)
                i += 1
            out = smoother.tick(now)
            w.write('/cmd_vel_smoothed', TWIST, now, twist_msg(out))
            if plant is not None and x is not None:
                x = step(plant, k / rate, x, out, 1.0 / rate)
                length = _plant_msgs(w, plant, x, now + tick_ns)
                if length is not None:
                    smoother.set_length(now + tick_ns, length)
            if k % round(rate) == 0:
                w.write('/diagnostics', DIAGNOSTICS, now, _diag_msg(smoother, now))
            if show and k % report_every == 0:
                print(f'\rreplay: {100 * k // n_ticks:3d} % of {(end - t0) / _NS:.0f} s',
                      end='', file=sys.stderr, flush=True)
        written = w.count
    if show:
        print('\rreplay: 100 %', file=sys.stderr)
    return ReplaySummary(n_ticks, len(msgs), written, (end - t0) / _NS)


def _apply(smoother: CommandSmoother, m: RawMessage, *, use_lengths: bool) -> None:
    msg = decode(m)
    if m.topic == '/cmd_vel':
        lin, ang = msg.linear, msg.angular
        smoother.set_command(m.stamp_ns, [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z])
    elif m.topic == '/estop':
        smoother.set_estop(bool(msg.data))
    elif use_lengths:
        smoother.set_length(m.stamp_ns, float(msg.data), index=1 if m.topic.endswith('_2') else 0)

