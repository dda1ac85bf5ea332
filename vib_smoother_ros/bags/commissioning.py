"""A commissioning recording, simulated: what an integrator records on site for ``identify``.

At each cable length, a move out and one back, each followed by free swing; the hoist between
lengths.  The smoother runs limits-only (bypass), so the moves swing.  Recorded: the operator's
``/cmd_vel``, the drive's ``/cmd_vel_smoothed``, the plant's ``/joint_states`` with white noise on
the swing joints (the tip deflection of a link, the wall elevation of a tank), and
``/cable_length`` with its own noise.
Used by the identify tests and benchmarks, and to try ``identify`` without a crane::

    python -m vib_smoother_ros.bags.commissioning out/commissioning --plant bridge_crane \\
        --set hook_offset_m=0.6 --lengths 6 9
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, open_writer
from vib_smoother_ros.bags.scenarios import START_NS
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.plants.registry import PLANT_NAMES, make_plant
from vib_smoother_ros.types import AXES, NS_PER_S

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

HOIST_MPS = 0.5
SENSED = ('swing', 'tip_deflection', 'wall_elevation')  # joints a sensor measures, noisily


def commissioning_bag(path: str | Path, plant_name: str, params: Mapping[str, object], *,
                      lengths: Sequence[float] | None, axis: str = 'linear.x',
                      speed: float = 0.3, swing_noise: float = 0.005, length_noise_m: float = 0.01,
                      rate_hz: float = 50.0, move_s: float = 3.0, swing_s: float = 30.0,
                      seed: int = 1, overwrite: bool = False) -> Path:
    """Simulate and write the recording (module docstring); ``lengths`` None for a plant whose
    cable is not measured.  Noise in the swing joint's unit (rad, or m for a link)."""
    rng = np.random.default_rng(seed)
    plant = make_plant(plant_name, params)
    driver = Driver(SmootherConfig.from_mapping({
        'mode': 'bypass', 'rate_hz': rate_hz, 'axes': ['linear.x'], 'max_velocity': [2.0] * 6,
        'max_acceleration': [1.0] * 6, 'command_timeout_s': 5.0, 'length_timeout_s': 0.0}),
        plant=plant)
    i = AXES.index(axis)
    script: list[tuple[float, list[float]]] = []
    current = (lengths or [0.0])[0]
    for ell in lengths or [0.0]:
        if ell != current:
            hoist = [0.0, 0.0, math.copysign(HOIST_MPS, current - ell), 0.0, 0.0, 0.0]
            script += [(abs(ell - current) / HOIST_MPS, hoist), (3.0, [0.0] * 6)]
            current = ell
        for sign in (1.0, -1.0):
            script += [(move_s, [sign * speed if k == i else 0.0 for k in range(6)]),
                       (swing_s, [0.0] * 6)]
    period = round(NS_PER_S / rate_hz)
    k = 0
    with open_writer(path, overwrite=overwrite) as w:
        w.set_metadata('vib_smoother.description', f'commissioning recording of {plant_name}')
        for seconds, cmd in script:
            for _ in range(int(seconds * rate_hz)):
                ns = START_NS + k * period
                driver.command(ns, np.array(cmd))
                w.write('/cmd_vel', codec.TWIST, ns, codec.twist(cmd))
                tick = driver.tick(ns)
                w.write('/cmd_vel_smoothed', codec.TWIST, ns, codec.twist(tick.command))
                joints = plant.joints(driver.x, tick.command)
                pos = [p + (rng.normal(0.0, swing_noise) if name.startswith(SENSED) else 0.0)
                       for name, (p, _) in joints.items()]
                w.write('/joint_states', codec.JOINT_STATE, ns,
                        codec.joint_state(ns, list(joints), pos, [v for _, v in joints.values()]))
                length = plant.cable_length(driver.x)
                if lengths is not None and length is not None:
                    w.write('/cable_length', codec.FLOAT64, ns,
                            codec.float64(length + rng.normal(0.0, length_noise_m)))
                k += 1
    return Path(path)


def main(argv: list[str] | None = None) -> int:
    """Write one simulated commissioning recording."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('out', type=Path, help='bag to write')
    ap.add_argument('--plant', default='bridge_crane', choices=PLANT_NAMES)
    ap.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                    help='a plant parameter (the hidden truth), e.g. hook_offset_m=0.6')
    ap.add_argument('--lengths', type=float, nargs='+', metavar='M',
                    help='cable lengths to record at (default: none recorded)')
    ap.add_argument('--axis', default='linear.x', choices=AXES)
    ap.add_argument('--speed', type=float, default=0.3, help='move speed [m/s or rad/s]')
    ap.add_argument('--overwrite', action='store_true', help='replace an existing bag')
    args = ap.parse_args(argv)
    params: dict[str, object] = {}
    for item in args.set:
        name, sep, value = item.partition('=')
        if not sep:
            print(f'commissioning: error: --set takes NAME=VALUE, got {item!r}', file=sys.stderr)
            return 2
        params[name] = yaml_value(value)
    if args.lengths:
        params.setdefault('cable_length_m', args.lengths[0])
    try:
        path = commissioning_bag(args.out, args.plant, params, lengths=args.lengths,
                                 axis=args.axis, speed=args.speed, overwrite=args.overwrite)
    except (BagError, ParamError) as err:
        print(f'commissioning: error: {err}'.splitlines()[0], file=sys.stderr)
        return 2
    print(f'wrote {path}')
    return 0


def yaml_value(text: str) -> object:
    """A --set value as YAML reads it (numbers, true/false, strings)."""
    import yaml

    return yaml.safe_load(text)


if __name__ == '__main__':
    raise SystemExit(main())
