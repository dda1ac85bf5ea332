"""Operator scenarios as MCAP bags: the fixtures in bags/, deterministic and seeded.

Each scenario is a joystick profile on ``/cmd_vel`` (geometry_msgs/Twist, 20 Hz, as a teleop
node sends) and, for machines with a cable, its length trace on ``/cable_length``
(std_msgs/Float64, 10 Hz, as an encoder reports; the flexible link has none).  The bag's custom
metadata names the config file the scenario is for.

    python -m vib_smoother_ros.bags.scenarios bags/            # the fixtures
    python -m vib_smoother_ros.bags.scenarios /tmp/big --hours 1   # a long one for benchmarks
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, open_writer
from vib_smoother_ros.types import NS_PER_S

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

CMD_HZ = 20.0
LENGTH_HZ = 10.0
START_NS = 1_700_000_000 * NS_PER_S  # a fixed epoch: bags are byte-identical run to run


@dataclass(frozen=True, slots=True)
class Scenario:
    """Commands (n, 6) at CMD_HZ, lengths (m,) at LENGTH_HZ (or None), and the config name."""

    name: str
    config: str
    description: str
    commands: FloatArray
    lengths: FloatArray | None


def _profile(seconds: float, *segments: tuple[float, float, int, float]) -> FloatArray:
    """Commands from (start_s, end_s, axis, value) segments, summed."""
    t = np.arange(int(seconds * CMD_HZ)) / CMD_HZ
    cmd = np.zeros((t.size, 6))
    for start, end, axis, value in segments:
        cmd[(t >= start) & (t < end), axis] += value
    return cmd


def _constant_length(seconds: float, length: float) -> FloatArray:
    return np.full(int(seconds * LENGTH_HZ), length)


def _random_teleop(seconds: float, seed: int) -> FloatArray:
    """Joystick held for 1-5 s at random levels, 30 % pauses, 0.3 s ramps like a thumb."""
    rng = np.random.default_rng(seed)
    n = int(seconds * CMD_HZ)
    cmd = np.zeros((n, 6))
    k = 0
    level = np.zeros(2)
    while k < n:
        hold = int(rng.uniform(1.0, 5.0) * CMD_HZ)
        target = np.zeros(2) if rng.random() < 0.3 else np.round(rng.uniform(-1, 1, 2), 1)
        ramp = np.linspace(0, 1, int(0.3 * CMD_HZ) + 1)[1:]
        seg = np.vstack([level + (target - level) * r for r in ramp] + [target] * hold)
        m = min(len(seg), n - k)
        cmd[k:k + m, :2] = seg[:m]
        k += m
        level = target
    cmd[-int(20 * CMD_HZ):] = 0.0  # end at rest so the last swing can be measured
    return cmd


def _hoist_travel() -> tuple[FloatArray, FloatArray]:
    """Travel at 0.8 m/s while the hoist lifts 4 m at the bridge crane's hoist limit, 0.3 m/s."""
    rate, start, lift = 0.3, 5.0, 4.0
    cmd = _profile(45.0, (2.0, 22.0, 0, 0.8), (start, start + lift / rate, 2, rate))
    t = np.arange(int(45.0 * LENGTH_HZ)) / LENGTH_HZ
    length = 12.0 - rate * np.clip(t - start, 0.0, lift / rate)  # 12 m -> 8 m while travelling
    return cmd, length


def scenarios(long_hours: float | None = None) -> list[Scenario]:
    """The fixture scenarios, or one long random teleop run of ``long_hours``."""
    if long_hours is not None:
        s = long_hours * 3600.0
        return [Scenario('teleop_long', 'bridge_crane', f'{long_hours:g} h of random teleop',
                         _random_teleop(s, seed=11), _constant_length(s, 5.0))]
    hoist_cmd, hoist_len = _hoist_travel()
    return [
        Scenario('full_speed', 'bridge_crane', 'full-speed start and stop of the trolley',
                 _profile(40.0, (2.0, 12.0, 0, 1.0)), _constant_length(40.0, 5.0)),
        Scenario('inching', 'bridge_crane', 'six short inching pulses',
                 _profile(45.0, *((2.0 + 3.0 * i, 2.5 + 3.0 * i, 0, 0.3) for i in range(6))),
                 _constant_length(45.0, 5.0)),
        Scenario('diagonal', 'bridge_crane', 'diagonal move, trolley and bridge together',
                 _profile(40.0, (2.0, 10.0, 0, 0.7), (2.0, 10.0, 1, 0.7)),
                 _constant_length(40.0, 5.0)),
        Scenario('random_teleop', 'bridge_crane', 'random teleoperation with pauses',
                 _random_teleop(90.0, seed=7), _constant_length(90.0, 5.0)),
        Scenario('hoist_travel', 'bridge_crane', 'hoisting 12 m -> 8 m during travel',
                 hoist_cmd, hoist_len),
        Scenario('tower_slew', 'tower_crane', 'slew with a trolley move along the jib',
                 _profile(60.0, (2.0, 22.0, 5, 0.1), (8.0, 14.0, 0, 0.5)),
                 _constant_length(60.0, 10.0)),
        Scenario('quadrotor_transport', 'quadrotor_slung_load', 'quadrotor carrying a load 12 m',
                 _profile(25.0, (2.0, 8.0, 0, 2.0)), _constant_length(25.0, 1.0)),
        Scenario('link_rotation', 'flexible_link', 'joint rotation back and forth',
                 _profile(10.0, (1.0, 2.5, 5, 1.0), (4.0, 5.5, 5, -1.0)), None),
        Scenario('dual_travel', 'dual_crane', 'dual crane: along the bar, then across it',
                 _profile(36.0, (2.0, 10.0, 0, 0.8), (18.0, 24.0, 1, 0.6)),
                 _constant_length(36.0, 5.0)),
        Scenario('helicopter_transport', 'helicopter_slung_load',
                 'helicopter carrying a load 36 m', _profile(40.0, (2.0, 14.0, 0, 3.0)),
                 _constant_length(40.0, 15.0)),
        Scenario('container_flight', 'quadrotor_slung_container',
                 'quadrotor carrying a liquid container 6 m', _profile(25.0, (2.0, 8.0, 0, 1.0)),
                 None),
        Scenario('tank_transfer', 'sloshing_tank', 'a liquid tank moved 0.8 m and back',
                 _profile(20.0, (2.0, 6.0, 0, 0.2), (10.0, 14.0, 0, -0.2)), None),
        Scenario('container_crane', 'pendulum_sloshing', 'a crane-hung liquid container moved 4 m',
                 _profile(25.0, (2.0, 10.0, 0, 0.5)), None),
        Scenario('container_link', 'link_sloshing', 'a link carrying a liquid container, and back',
                 _profile(10.0, (1.0, 2.5, 5, 0.2), (4.0, 5.5, 5, -0.2)), None),
    ]


def write_scenario(s: Scenario, out_dir: Path, *, overwrite: bool = False) -> Path:
    """Write one scenario as ``out_dir/<name>`` (a rosbag2 directory with MCAP storage)."""
    path = out_dir / s.name
    with open_writer(path, overwrite=overwrite) as w:
        w.set_metadata('vib_smoother.config', s.config)
        w.set_metadata('vib_smoother.description', s.description)
        events: list[tuple[int, str, object]] = [
            (START_NS + round(k * NS_PER_S / CMD_HZ), '/cmd_vel', c)
            for k, c in enumerate(s.commands)]
        if s.lengths is not None:
            events += [(START_NS + round(k * NS_PER_S / LENGTH_HZ), '/cable_length', x)
                       for k, x in enumerate(s.lengths)]
        events.sort(key=lambda e: (e[0], e[1]))
        for stamp, topic, value in events:
            if topic == '/cmd_vel':
                w.write(topic, codec.TWIST, stamp, codec.twist(value))  # type: ignore[arg-type]
            else:
                w.write(topic, codec.FLOAT64, stamp, codec.float64(value))  # type: ignore[arg-type]
    return path


def main(argv: list[str] | None = None) -> int:
    """Write the fixture bags (or one long bag) into a folder."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('out', type=Path, help='folder to write the bags into')
    ap.add_argument('--hours', type=float, help='write one long random teleop bag instead')
    ap.add_argument('--overwrite', action='store_true', help='replace bags that exist')
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        for s in scenarios(args.hours):
            print(f'{write_scenario(s, args.out, overwrite=args.overwrite)}: {s.description}')
    except BagError as err:
        print(f'scenarios: error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
