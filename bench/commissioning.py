"""Commissioning figures: identify's speed on a 1-hour bag, the live tracker's convergence in
swing periods, and the payoff -- short shapers tuned by identify against the unshaped residual
(the rigging offset hidden from the tuning)."""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.swing import HOIST_PROFILES
from vib_smoother_ros.bags.commissioning import commissioning_bag
from vib_smoother_ros.bags.identify import identify
from vib_smoother_ros.bags.io import iter_messages, open_writer
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver, full_speed_move, run_commands
from vib_smoother_ros.engine.tracking import FrequencyTracker
from vib_smoother_ros.plants.metrics import move_metrics, reduction
from vib_smoother_ros.plants.registry import make_plant

CRANES = {'bridge crane': ('bridge_crane', {'cable_length_m': 8.0, 'hook_offset_m': 0.8,
                                            'planar': True}, [8.0, 12.0]),
          'tower crane': ('tower_crane', {'cable_length_m': 10.0, 'hook_offset_m': 0.5},
                          [10.0, 14.0])}


def identify_speed(quick: bool) -> dict[str, float]:
    """identify on a long bag: a simulated recording repeated to ``hours`` of bag time."""
    hours = 0.05 if quick else 1.0
    with tempfile.TemporaryDirectory() as tmp:
        one = commissioning_bag(Path(tmp) / 'one', 'bridge_crane',
                                {'cable_length_m': 6.0, 'hook_offset_m': 0.6, 'planar': True},
                                lengths=[6.0, 9.0])
        msgs = list(iter_messages(one))
        span = msgs[-1].stamp_ns - msgs[0].stamp_ns + 20_000_000
        repeats = max(1, math.ceil(hours * 3600e9 / span))
        with open_writer(Path(tmp) / 'long') as w:
            for r in range(repeats):
                for m in msgs:
                    w.write(m.topic, m.msgtype, m.stamp_ns + r * span, m.data)
        t0 = time.perf_counter()
        ident = identify([Path(tmp) / 'long'])
        wall = time.perf_counter() - t0
    return {'bag_hours': repeats * span / 3600e9, 'wall_s': wall,
            'segments': len(ident.segments), 'rigging_offset_m': ident.rigging_offset_m}


def tracker_convergence(quick: bool) -> list[dict[str, float]]:
    """Free swing of 0.05 rad with 0.005 rad rms noise: periods until the live estimate is
    accepted within 1 %."""
    rows = []
    rng = np.random.default_rng(3)
    cases = [(0.2, 0.01, 50.0)] if quick else [(0.12, 0.0, 50.0), (0.2, 0.01, 50.0),
                                               (0.55, 0.03, 100.0), (1.5, 0.02, 200.0)]
    for f, zeta, rate in cases:
        tracker = FrequencyTracker(rate, prior_hz=0.7 * f)
        w = 2 * math.pi * f
        first = math.nan
        for k in range(int(10 / f * rate)):
            t = k / rate
            theta = 0.05 * math.exp(-zeta * w * t) * math.cos(w * t) + rng.normal(0.0, 0.005)
            est = tracker.update(round(t * 1e9), theta, 0.0)
            if math.isnan(first) and est is not None and abs(est / f - 1.0) < 0.01:
                first = t
        rows.append({'frequency_hz': f, 'damping': zeta, 'rate_hz': rate,
                     'periods': first * f, 'final_error': (tracker.accepted() or math.nan) / f - 1})
    return rows


def _residual(plant_name: str, params: dict[str, object], cfg: dict[str, object],
              cmd: np.ndarray, rate: float) -> float:
    driver = Driver(SmootherConfig.from_mapping(cfg), plant=make_plant(plant_name, params))
    tr = run_commands(driver, cmd)
    end = np.flatnonzero(cmd[:, 0] != 0.0)[-1] / rate
    return move_metrics(tr.t, tr.command[:, 0], tr.t, tr.swing, operator_end_s=end
                        ).residual_swing_rad


def commissioned(quick: bool) -> list[dict[str, object]]:
    """ZV and MZV tuned by identify (pendulum law, identified offset) against the unshaped
    residual, and against the same shapers told no offset: a full-speed move at the design
    length, and the hoisting move of section 1 (9 m -> 4 m during travel).  The commissioned
    configuration names the hoist (``hoist_axis``: the look-ahead, docs/theory.md 4.6); "no
    look-ahead" is the same without it."""
    rate = 50.0
    rows: list[dict[str, object]] = []
    cranes = list(CRANES.items())[:1] if quick else CRANES.items()
    for label, (plant, params, lengths) in cranes:
        with tempfile.TemporaryDirectory() as tmp:
            ident = identify([commissioning_bag(Path(tmp) / 'c', plant, params,
                                                lengths=lengths)])
        offset = ident.rigging_offset_m or 0.0
        base = {'tuning': 'pendulum', 'axes': ['linear.x'], 'rate_hz': rate,
                'max_acceleration': [0.5] * 6, 'length_timeout_s': 0.0, 'min_length_m': 1.0,
                'max_length_m': 20.0, 'cable_length_m': params['cable_length_m'],
                'hoist_axis': 'linear.z'}
        t = np.arange(int(70 * rate)) / rate
        hoist = np.zeros((t.size, 6))
        hoist[(t >= 1.0) & (t < 11.0), 0] = 0.8
        start, duration = HOIST_PROFILES['whole move']
        hoist[(t >= start) & (t < start + duration), 2] = 5.0 / duration
        moves = {'full speed': (params, full_speed_move(0, 1.0, 10.0, 30.0, rate)),
                 'hoisting 9 -> 4 m': ({**params, 'cable_length_m': 9.0}, hoist)}
        for move, (p, cmd) in moves.items():
            cfg = {**base, 'cable_length_m': p['cable_length_m']}
            raw = _residual(plant, p, {**cfg, 'shaper': 'none'}, cmd, rate)
            for shaper in ('zv',) if quick else ('zv', 'mzv'):
                tuned = _residual(plant, p, {**cfg, 'shaper': shaper, 'rigging_offset_m': offset},
                                  cmd, rate)
                naive = _residual(plant, p, {**cfg, 'shaper': shaper}, cmd, rate)
                blind = _residual(plant, p, {**cfg, 'shaper': shaper, 'rigging_offset_m': offset,
                                             'hoist_axis': ''}, cmd, rate)
                rows.append({'case': label, 'move': move, 'shaper': shaper,
                             'identified_offset_m': offset, 'true_offset_m': params['hook_offset_m'],
                             'unshaped': raw, 'commissioned': tuned, 'no_offset': naive,
                             'no_look_ahead': blind,
                             'commissioned_share': 1.0 - reduction(raw, tuned),
                             'no_look_ahead_share': 1.0 - reduction(raw, blind),
                             'no_offset_share': 1.0 - reduction(raw, naive)})
    return rows
