"""Closed-loop evidence per plant: full-speed start and stop, unshaped against shaped.

The smoother is tuned from the plant's own mode function (``modes``), never from a formula the
plant shares with it.  Residual swing is measured over the last 30 s, after the command stopped.
"""

import pytest

from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.closed_loop import full_speed_move, run_closed_loop
from vib_smoother_ros.plants.metrics import move_metrics, reduction
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.shaping.config import SmootherConfig
from vib_smoother_ros.shaping.smoother import CommandSmoother

RATE = 50.0

# plant, parameters, axis, speed, shaped axes, required reduction of residual swing
CASES = [
    ('bridge_crane', {'cable_length_m': 8.0}, 0, 1.0, ['linear.x'], 0.95),
    ('double_pendulum', {'cable_length_m': 6.0, 'rigging_length_m': 2.0}, 0, 1.0,
     ['linear.x'], 0.95),
    ('tower_crane', {'cable_length_m': 12.0}, 5, 0.1, ['angular.z'], 0.95),
    ('tower_crane', {'cable_length_m': 12.0}, 0, 1.0, ['linear.x'], 0.95),
    ('distributed_payload', {}, 0, 1.0, ['linear.x'], 0.95),
    ('quadrotor_slung_load', {}, 0, 2.0, ['linear.x'], 0.80),
    ('flexible_link', {'frequency_hz': 5.0}, 5, 1.0, ['angular.z'], 0.95),
]


def residual(plant, shaper, axis, speed, axes, frequency):
    cfg = SmootherConfig.from_mapping({
        'shaper': shaper, 'tuning': 'frequency', 'frequency_hz': frequency, 'axes': axes,
        'rate_hz': RATE, 'max_velocity': [3.0] * 6, 'max_acceleration': [10.0] * 6,
        'command_timeout_s': 1.0})
    move_s = 20.0 if axis != 5 or speed < 0.5 else 2.0
    cmd = full_speed_move(axis, speed, move_s, 30.0, RATE)
    tr = run_closed_loop(plant, CommandSmoother(cfg), cmd, feed_length=False)
    return move_metrics(tr.t, tr.swing, tr.command[:, axis]).residual_swing


@pytest.mark.parametrize(('name', 'params', 'axis', 'speed', 'axes', 'required'), CASES,
                         ids=[f'{c[0]}-axis{c[2]}' for c in CASES])
def test_shaped_move_removes_residual_swing(name, params, axis, speed, axes, required):
    """Two-piece smoother tuned to the plant's lowest mode removes >= the stated share."""
    plant = make_plant(name, params)
    f_low = modes(plant)[0][0]
    raw = residual(plant, 'none', axis, speed, axes, f_low)
    shaped = residual(plant, 'two-piece', axis, speed, axes, f_low)
    assert raw > 1e-4  # the unshaped move really swings
    assert reduction(raw, shaped) >= required
