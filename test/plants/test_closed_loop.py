"""Closed-loop evidence per plant: full-speed start and stop, unshaped against shaped.

Every registry entry's evidence cases run (``PlantDef.evidence``).  The smoother is tuned from
the plant's own mode function (``modes``), never from a formula the plant shares with it.  The
closed loop is the one driver with the plant behind it.  Residual swing is measured over 30 s
after the command stopped.
"""

from pathlib import Path

import pytest

from bench.swing import HOIST_PROFILES, hoisting_move
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver, full_speed_move, run_commands
from vib_smoother_ros.engine.settings import smoother_from_files
from vib_smoother_ros.plants.base import loop_time_constant_s, modes
from vib_smoother_ros.plants.metrics import move_metrics, reduction
from vib_smoother_ros.plants.registry import PLANTS, make_plant
from vib_smoother_ros.plants.settings import plant_from_files
from vib_smoother_ros.shaping.designs import SHAPERS as SHAPER_DEFS
from vib_smoother_ros.types import AXES

RATE = 50.0
ROOT = Path(__file__).resolve().parents[2]
REQUIRED = {'quadrotor_slung_load': 0.98}
CASES = [(e.name, axis, speed, params) for e in PLANTS for axis, speed, params in e.evidence]


def residual(name, params, shaper, axis, speed, frequency, **tuning):
    cfg = SmootherConfig.from_mapping({
        'shaper': shaper, 'tuning': 'frequency', 'frequency_hz': frequency,
        'axes': (AXES[axis],), 'rate_hz': RATE, 'max_velocity': [3.0] * 6,
        'max_acceleration': [10.0] * 6, 'command_timeout_s': 1.0, **tuning})
    move_s = 20.0 if axis != 5 or speed < 0.5 else 2.0
    cmd = full_speed_move(axis, speed, move_s, 30.0, RATE)
    tr = run_commands(Driver(cfg, plant=make_plant(name, params)), cmd)
    m = move_metrics(tr.t, tr.command[:, axis], tr.t, tr.swing)
    return m.residual_swing_rad


@pytest.mark.parametrize(('name', 'axis', 'speed', 'params'), CASES,
                         ids=[f'{c[0]}-{AXES[c[1]]}' for c in CASES])
def test_shaped_move_removes_residual_swing(name, axis, speed, params):
    """A two-piece smoother tuned to the plant's lowest mode (frequency and damping) removes
    >= 95 % (>= 98 % for the quadrotor, whose velocity loop gets a lead at its own real mode)."""
    plant = make_plant(name, params)
    (f_low, zeta), *_ = modes(plant).oscillatory
    tuning = {'damping_ratio': zeta}
    if 'vx' in plant.state_labels:  # a vehicle: compensate its velocity loop
        tuning['lead_time_s'] = loop_time_constant_s(plant, 'vx')
    raw = residual(name, params, 'none', axis, speed, f_low)
    shaped = residual(name, params, 'two-piece', axis, speed, f_low, **tuning)
    assert raw > 1e-4  # the unshaped move really swings
    assert reduction(raw, shaped) >= REQUIRED.get(name, 0.95)


def test_the_shipped_quadrotor_config_leaves_two_percent_of_bypass():
    """config/quadrotor_slung_load.yaml on a full-speed transport (1 m/s for 8 s, 1 m cable):
    at most 2 % of the residual swing of the same config in bypass."""
    cfg_file = ROOT / 'config' / 'quadrotor_slung_load.yaml'
    config, _, _ = smoother_from_files([cfg_file])
    _, plant_params, _ = plant_from_files([cfg_file])
    rate = config.rate_hz
    cmd = full_speed_move(0, 1.0, 8.0, 30.0, rate)

    def run(cfg):
        plant = make_plant('quadrotor_slung_load', plant_params)
        tr = run_commands(Driver(cfg, plant=plant), cmd)
        return move_metrics(tr.t, tr.command[:, 0], tr.t, tr.swing).residual_swing_rad

    shaped, bypass = run(config), run(config.replace(mode='bypass'))
    assert bypass > 0.05
    assert shaped <= 0.02 * bypass


HOIST_SHAPERS = ['zv', 'zvd', 'ei', 'two-piece', 'three-piece']


@pytest.mark.parametrize('hoist', [(1.0, 10.0), (2.0, 5.0)], ids=['whole-move', 'early'])
@pytest.mark.parametrize('shaper', HOIST_SHAPERS)
def test_hoisting_keeps_the_distance_and_the_swing_reduction(shaper, hoist):
    """Hoisting 9 m -> 4 m during a 0.8 m/s move of 8 m, in closed loop on the bridge crane: the
    live retune travels 8 m (within 1 cm) and leaves at most the residual of a kernel frozen at
    9 m (0.8 x for the two-piece)."""
    x_live, live = hoisting_move(shaper, 'pendulum', hoist)
    _, frozen = hoisting_move(shaper, 'frequency', hoist)
    assert x_live == pytest.approx(8.0, abs=0.01)
    assert live <= (0.8 if shaper == 'two-piece' else 1.0) * frozen


LOOK_AHEAD_CASES = [(shaper, profile) for shaper in (d.name for d in SHAPER_DEFS
                                                     if d.family != 'none')
                    for profile in HOIST_PROFILES
                    if profile == 'whole move' or shaper in ('mzv', 'two-piece', 'four-piece')]
"""Every shaper with the hoist over the whole move; every profile for the shapers a live retune
without the look-ahead lost to a frozen kernel (bench/results.md has all 44)."""


@pytest.mark.parametrize(('shaper', 'profile'), LOOK_AHEAD_CASES)
def test_hoisting_with_the_look_ahead_beats_a_frozen_kernel_for_every_shaper(shaper, profile):
    """The issue's bound: with the hoist named (hoist_axis, the look-ahead), the live retune
    leaves at most the residual of a kernel frozen at 9 m, 0.8 x for the two-piece, and travels
    8 m within 1 cm (closed loop, bridge crane)."""
    hoist = HOIST_PROFILES[profile]
    x_live, live = hoisting_move(shaper, 'pendulum', hoist, hoist_axis='linear.z')
    _, frozen = hoisting_move(shaper, 'frequency', hoist)
    assert x_live == pytest.approx(8.0, abs=0.01)
    assert live <= (0.8 if shaper == 'two-piece' else 1.0) * frozen
