"""Swing table: residual swing per filter, plant, profile and length error, in one run.

Every filter runs in the same closed loop (engine + plant, :mod:`vib_smoother_ros.plants`),
tuned from the plant's own modes at the design length (frequency and damping; for a vehicle,
the smoothers of two or more pieces also get the lead of its velocity loop); the plant's actual
cable is the design length x 0.75, 1 or 1.25.  The baseline a crane integrator would otherwise
pick is a trapezoidal acceleration ramp (a velocity smoother like nav2's); each shaper's row also
gives the residual of a ramp with the same added delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vib_smoother_ros.engine.config import MAX_STOP_S, SmootherConfig
from vib_smoother_ros.engine.driver import Driver, run_commands
from vib_smoother_ros.plants.base import loop_time_constant_s, modes
from vib_smoother_ros.plants.metrics import move_metrics
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.shaping.designs import SHAPERS, design
from vib_smoother_ros.shaping.kernels import Box
from vib_smoother_ros.shaping.tuning import pendulum_hz

RATE = 25.0
STEP = 0.02
FILTERS = ['zv', 'zvd', 'mzv', 'ei', 'mei', 'one-piece', 'two-piece', 'three-piece', 'four-piece']


@dataclass(frozen=True)
class Case:
    """A plant at its design length and the axis and speed of the moves."""

    label: str
    plant: str
    params: dict[str, float]
    axis: int
    speed: float
    axes: tuple[str, ...]
    scaled: str = 'cable_length_m'  # the parameter the 'length' column scales (model error)


CASES = [
    Case('bridge crane, 8 m', 'bridge_crane', {'cable_length_m': 8.0}, 0, 1.0, ('linear.x',)),
    Case('double pendulum, 6 m + 2 m', 'double_pendulum',
         {'cable_length_m': 6.0, 'rigging_length_m': 2.0, 'hook_mass_kg': 100.0,
          'payload_mass_kg': 500.0}, 0, 1.0, ('linear.x',)),
    Case('tower crane slew, 12 m', 'tower_crane', {'cable_length_m': 12.0}, 5, 0.1,
         ('angular.z',)),
    Case('sloshing tank, 1 m, 0.5 m deep', 'sloshing_tank', {'tank_length_m': 1.0}, 0, 0.2,
         ('linear.x',), 'tank_length_m'),
    Case('container on a 5 m cable', 'pendulum_sloshing', {'cable_length_m': 5.0}, 0, 0.5,
         ('linear.x',)),
    Case('container on a flexible link', 'link_sloshing', {'link_frequency_hz': 3.0}, 5, 0.2,
         ('angular.z',), 'link_frequency_hz'),
    Case('quadrotor slung load, 1 m', 'quadrotor_slung_load', {'cable_length_m': 1.0}, 0, 2.0,
         ('linear.x',)),
    Case('dual crane, bar on 5 m cables', 'dual_crane', {'cable_length_m': 5.0}, 0, 1.0,
         ('linear.x', 'linear.y')),
    Case('helicopter slung load, 15 m', 'helicopter_slung_load', {'cable_length_m': 15.0}, 0, 3.0,
         ('linear.x',)),
    Case('quadrotor liquid container, 1 m', 'quadrotor_slung_container', {'cable_length_m': 1.0},
         0, 1.0, ('linear.x',)),
]


def profile(kind: str, axis: int, speed: float, rest_s: float) -> np.ndarray:
    """Operator commands at RATE: a full-speed move, or four inching pulses."""
    if kind == 'full':
        segs = [(0.0, 12.0, speed)]
    else:
        segs = [(4.0 * i, 4.0 * i + 1.0, 0.3 * speed) for i in range(4)]
    end = segs[-1][1] + rest_s
    t = np.arange(int(end * RATE)) / RATE
    cmd = np.zeros((t.size, 6))
    for a, b, v in segs:
        cmd[(t >= a) & (t < b), axis] = v
    return cmd


def _run(case: Case, actual_scale: float, shaper: str, f_design: float, kind: str, *,
         accel: float = 50.0, extra: dict[str, object] | None = None,
         cmd: np.ndarray | None = None) -> dict[str, float]:
    params = dict(case.params)
    params[case.scaled] = case.params[case.scaled] * actual_scale
    plant = make_plant(case.plant, params)
    values: dict[str, object] = {
        'shaper': shaper, 'tuning': 'frequency', 'frequency_hz': f_design, 'rate_hz': RATE,
        'axes': list(case.axes), 'max_acceleration': [accel] * 6,  # speed: never the limit
        'max_velocity': [min(5.0, accel * MAX_STOP_S)] * 6,
        'command_timeout_s': 1.0, 'min_length_m': 0.2, 'max_length_m': 60.0,
        'length_timeout_s': 0.0, 'max_length_rate_mps': 5.0}
    values.update(extra or {})
    driver = Driver(SmootherConfig.from_mapping(values), plant=plant, plant_step_s=STEP)
    rest = 30.0
    cmd = profile(kind, case.axis, case.speed, rest) if cmd is None else cmd
    tr = run_commands(driver, cmd)
    op_end = np.flatnonzero(cmd[:, case.axis] != 0.0)[-1] / RATE
    m = move_metrics(tr.t, tr.command[:, case.axis], tr.t, tr.swing, operator_end_s=op_end)
    return {'residual': m.residual_swing_rad, 'peak': m.peak_swing_rad, 'move_s': m.move_s,
            'delay_s': m.delay_s, 'distance': m.distance_m, 'trace': tr, 'plant': plant}


def swing_table(quick: bool = False) -> list[dict[str, object]]:
    """Rows: case, profile, length scale, filter, metrics, same-delay ramp residual."""
    rows: list[dict[str, object]] = []
    cases = CASES[:1] if quick else CASES
    filters = [*FILTERS[:2], 'two-piece'] if quick else FILTERS
    for case in cases:
        plant = make_plant(case.plant, case.params)
        (f1, zeta), *_ = modes(plant).oscillatory
        lead = loop_time_constant_s(plant, 'vx') if 'vx' in plant.state_labels else 0.0
        for kind, scales in (('full', (0.75, 1.0, 1.25)), ('inching', (0.75, 1.0, 1.25))):
            for scale in (scales[:1] if quick else scales):
                raw = _run(case, scale, 'none', f1, kind)
                rows.append(_row(case, kind, scale, 'unshaped', raw, raw, None))
                for name in filters:
                    tuning = {'damping_ratio': zeta, **(
                        {'lead_time_s': lead} if lead and takes_lead(name) else {})}
                    r = _run(case, scale, name, f1, kind, extra=tuning)
                    ramp = None
                    if kind == 'full' and r['delay_s'] > 0.0:
                        accel = case.speed / r['delay_s']
                        ramp = _run(case, scale, 'none', f1, kind, accel=accel)['residual']
                    rows.append(_row(case, kind, scale, name, r, raw, ramp))
    return rows


def takes_lead(shaper: str) -> bool:
    """A lead goes only after two or more boxes (docs/theory.md 3.7)."""
    return sum(isinstance(f, Box) for f in design(shaper, frequency_hz=1.0).factors) >= 2


def _row(case: Case, kind: str, scale: float, name: str, r: dict[str, float],
         raw: dict[str, float], ramp: float | None) -> dict[str, object]:
    removed = 1.0 - r['residual'] / raw['residual'] if raw['residual'] > 0 else 0.0
    per_s = removed / r['delay_s'] if r['delay_s'] > 1e-9 else float('nan')
    return {'case': case.label, 'profile': kind, 'length_scale': scale, 'filter': name,
            'residual': r['residual'], 'peak': r['peak'], 'move_s': r['move_s'],
            'delay_s': r['delay_s'], 'removed': removed, 'removed_per_s': per_s,
            'ramp_residual': ramp}


def double_pendulum_modes(quick: bool = False) -> list[dict[str, object]]:
    """Two-mode forms, and the smoothers' claim: the second mode is cut without being known."""
    case = CASES[1]
    p = make_plant(case.plant, case.params)
    (f1, _), (f2, _) = modes(p).oscillatory[:2]
    rows = []
    mass_ratio = case.params['payload_mass_kg'] / case.params['hook_mass_kg']
    two_mode = {'tuning': 'double_pendulum', 'cable_length_m': case.params['cable_length_m'],
                'second_length_m': case.params['rigging_length_m'], 'mass_ratio': mass_ratio}
    variants = [('unshaped', 'none', {}), ('zv at mode 1', 'zv', {}),
                ('two-piece at mode 1', 'two-piece', {}), ('zv x2 (both modes)', 'zv', two_mode),
                ('two-piece x2 (both modes)', 'two-piece', two_mode)]
    for label, shaper, extra in variants[:3] if quick else variants:
        r = _run(case, 1.0, shaper, f1, 'full', extra=extra)
        tr = r['trace']
        # second-mode content of the payload's swing relative to the hook, after the stop
        zero = np.zeros(6)
        rel = np.array([r['plant'].joints(x, zero)['swing_x'][0]
                        - r['plant'].joints(x, zero)['hook_swing_x'][0] for x in tr.x])
        late = tr.t > tr.t[-1] - 20.0
        amp2 = _amplitude_at(tr.t[late], rel[late], f2)
        rows.append({'variant': label, 'residual': r['residual'], 'delay_s': r['delay_s'],
                     'mode2_amplitude': amp2, 'f1_hz': f1, 'f2_hz': f2})
    return rows


def _amplitude_at(t: np.ndarray, y: np.ndarray, f: float) -> float:
    """Least-squares amplitude of the component of y at frequency f [same unit as y]."""
    w = 2 * math.pi * f
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


HOIST_PROFILES = {'whole move': (1.0, 10.0), 'early': (2.0, 5.0), 'late': (6.0, 5.0),
                  'fast, early': (1.5, 2.5)}
"""Hoist 9 m -> 4 m during the move: (start, duration) [s]."""


def hoisting_move(shaper: str, tuning: str, hoist: tuple[float, float], *,
                  conserve_distance: bool = True, hoist_axis: str = '') -> tuple[float, float]:
    """0.8 m/s for an 8 m move of a bridge crane (planar) while the hoist shortens the cable
    9 m -> 4 m over ``hoist`` (start, duration) [s], in closed loop; ``tuning`` 'pendulum' retunes
    live from the plant's cable, 'frequency' keeps the kernel of 9 m; ``hoist_axis`` 'linear.z'
    adds the look-ahead.  Returns the trolley's travel [m] and the residual
    swing [rad].  The hoist (passed through, not shaped) may move at
    2 m/s and 2 m/s^2, so that every profile's 5 m are hoisted in its time; a run whose cable does
    not end at 4 m is an error, not a row."""
    rate = 50.0
    plant = make_plant('bridge_crane', {'cable_length_m': 9.0, 'planar': True})
    cfg = SmootherConfig.from_mapping({
        'shaper': shaper, 'tuning': tuning, 'frequency_hz': pendulum_hz(length_m=9.0),
        'cable_length_m': 9.0, 'conserve_distance': conserve_distance, 'hoist_axis': hoist_axis,
        'axes': ('linear.x',), 'rate_hz': rate, 'max_velocity': (1.0, 1.0, 2.0, 1.0, 1.0, 1.0),
        'max_acceleration': (0.5, 0.5, 2.0, 0.5, 0.5, 0.5),
        'min_length_m': 1.0, 'max_length_m': 12.0, 'length_timeout_s': 0.0})
    t = np.arange(int(70 * rate)) / rate
    cmd = np.zeros((t.size, 6))
    cmd[(t >= 1.0) & (t < 11.0), 0] = 0.8
    start, duration = hoist
    cmd[(t >= start) & (t < start + duration), 2] = 5.0 / duration
    driver = Driver(cfg, plant=plant, plant_step_s=0.01)
    tr = run_commands(driver, cmd)
    cable = plant.cable_length(tr.x[-1])
    if cable is None or abs(cable - 4.0) > 0.01:
        msg = f'hoist {hoist}: the cable ends at {cable} m, not 4 m'
        raise RuntimeError(msg)
    m = move_metrics(tr.t, tr.command[:, 0], tr.t, tr.swing, operator_end_s=11.0)
    return float(driver.x[0]), m.residual_swing_rad


def hoisting(quick: bool = False) -> list[dict[str, object]]:
    """Per shaper and hoist profile: distance commanded (8 m) against travelled, live (distance
    kept, and without the correction) and with the look-ahead against frozen, and the residual
    swings."""
    shapers = ['two-piece'] if quick else [d.name for d in SHAPERS if d.family != 'none']
    profiles = list(HOIST_PROFILES.items())[:1] if quick else HOIST_PROFILES.items()
    rows = []
    for shaper in shapers:
        for label, hoist in profiles:
            x_live, live = hoisting_move(shaper, 'pendulum', hoist)
            x_plain, plain = hoisting_move(shaper, 'pendulum', hoist, conserve_distance=False)
            x_ahead, ahead = hoisting_move(shaper, 'pendulum', hoist, hoist_axis='linear.z')
            x_frozen, frozen = hoisting_move(shaper, 'frequency', hoist)
            rows.append({'filter': shaper, 'hoist': label, 'commanded_m': 8.0,
                         'live_m': x_live, 'uncorrected_m': x_plain, 'look_ahead_m': x_ahead,
                         'frozen_m': x_frozen, 'live': live, 'uncorrected': plain,
                         'look_ahead': ahead, 'frozen': frozen,
                         'ratio': live / frozen if frozen > 0 else float('nan'),
                         'look_ahead_ratio': ahead / frozen if frozen > 0 else float('nan')})
    return rows


HOIST_STARTS_S = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
"""Start times of the hoist [s] in :func:`hoist_timing` (the move accelerates at 1-2.6 s and
stops from 11 s)."""


def hoist_timing(quick: bool = False) -> list[dict[str, object]]:
    """Live retune, without and with the look-ahead, against the kernel frozen at 9 m, per shaper
    and hoist duration (5 s, and 2.5 s: the fast hoist), over the hoist's start times
    :data:`HOIST_STARTS_S`: in how many the live residual is no larger, the median ratio and the
    mean residuals [rad].  One profile of :func:`hoisting` is one start time; this says whether
    its verdict is the shaper's or the timing's."""
    shapers = ['two-piece'] if quick else [d.name for d in SHAPERS if d.family != 'none']
    starts = HOIST_STARTS_S[3:5] if quick else HOIST_STARTS_S
    rows = []
    for shaper in shapers:
        for duration in ((2.5,) if quick else (5.0, 2.5)):
            runs = [(hoisting_move(shaper, 'pendulum', (s, duration))[1],
                     hoisting_move(shaper, 'pendulum', (s, duration), hoist_axis='linear.z')[1],
                     hoisting_move(shaper, 'frequency', (s, duration))[1]) for s in starts]
            ratios = [live / frozen for live, _, frozen in runs]
            ahead = [a / frozen for _, a, frozen in runs]
            rows.append({'filter': shaper, 'hoist_s': duration, 'timings': len(runs),
                         'live_wins': sum(r <= 1.0 for r in ratios),
                         'median_ratio': float(np.median(ratios)),
                         'worst_ratio': max(ratios),
                         'look_ahead_wins': sum(r <= 1.0 for r in ahead),
                         'look_ahead_median': float(np.median(ahead)),
                         'look_ahead_worst': max(ahead),
                         'mean_live': float(np.mean([r[0] for r in runs])),
                         'mean_look_ahead': float(np.mean([r[1] for r in runs])),
                         'mean_frozen': float(np.mean([r[2] for r in runs]))})
    return rows
