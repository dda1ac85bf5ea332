"""``make bench``: engine cost against rope length (with a dense-scatter baseline, same run) and
offline throughput.  Writes bench/results.md and bench/results.json.  ``--quick`` (CI) runs each
part once on small inputs so that a broken benchmark fails CI.

Timings are medians over interleaved repetitions: the machine is shared and noisy, so absolute
figures vary from run to run; the ratios of paired runs are what to read.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vib_smoother_ros.shaping.config import SmootherConfig
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.shaping.smoother import CommandSmoother

OUT = Path(__file__).resolve().parent
AXES3 = ['linear.x', 'linear.y', 'angular.z']


def _config(length_m: float, rate_hz: float) -> SmootherConfig:
    return SmootherConfig.from_mapping({'cable_length_m': length_m, 'rate_hz': rate_hz,
                                        'axes': AXES3, 'max_length_m': 60.0})


class DenseScatter:
    """Baseline: the obvious scatter, every tap added into a ring for every changed input."""

    def __init__(self, taps: np.ndarray, axes: int) -> None:
        self.taps = taps
        self.ring = np.zeros((axes, 2 * taps.size))
        self.u = np.zeros(axes)
        self.t = 0

    def tick(self, u: np.ndarray) -> np.ndarray:
        n = self.taps.size
        k = self.t % n
        d = u - self.u
        self.u = u.copy()
        for a in np.flatnonzero(d):
            self.ring[a, k:k + n] += d[a] * self.taps
        out = self.ring[:, k].copy()
        self.ring[:, k] = 0.0
        if k == n - 1:  # fold the second half back
            self.ring[:, :n] += self.ring[:, n:]
            self.ring[:, n:] = 0.0
        self.t += 1
        return out


def tick_cost(length_m: float, rate_hz: float, ticks: int, reps: int) -> dict[str, float]:
    """Median microseconds per tick: engine vs dense baseline, joystick moving every tick."""
    rng = np.random.default_rng(1)
    cmds = np.cumsum(rng.normal(0, 0.002, (ticks, 6)), axis=0).clip(-1, 1)
    cfg = _config(length_m, rate_hz)
    taps = fir_taps(cfg.design('two-piece', length_m), rate_hz)
    eng_t, base_t = [], []
    for _ in range(reps):
        eng = CommandSmoother(cfg)
        dt_ns = round(1e9 / rate_hz)
        t0 = time.perf_counter()
        for k in range(ticks):
            eng.set_command(k * dt_ns, cmds[k])
            eng.tick(k * dt_ns)
        eng_t.append((time.perf_counter() - t0) / ticks)
        base = DenseScatter(taps, 3)
        t0 = time.perf_counter()
        for k in range(ticks):
            base.tick(cmds[k, [0, 1, 5]])
        base_t.append((time.perf_counter() - t0) / ticks)
    return {'length_m': length_m, 'rate_hz': rate_hz, 'taps': int(taps.size),
            'engine_us': 1e6 * float(np.median(eng_t)), 'dense_us': 1e6 * float(np.median(base_t))}


def offline_hour(seconds: float) -> dict[str, float]:
    """Throughput of the engine alone over a recorded operator log at 100 Hz."""
    rate = 100.0
    n = int(seconds * rate)
    rng = np.random.default_rng(2)
    segments = rng.integers(50, 800, n // 50 + 1)
    levels = rng.uniform(-1, 1, segments.size) * (rng.random(segments.size) > 0.3)
    x = np.repeat(levels, segments)[:n]
    eng = CommandSmoother(SmootherConfig.from_mapping({'cable_length_m': 8.0}))
    t0 = time.perf_counter()
    for k in range(n):
        stamp = k * 10_000_000
        eng.set_command(stamp, (x[k], 0.5 * x[k], 0.0, 0.0, 0.0, 0.0))
        eng.tick(stamp)
    wall = time.perf_counter() - t0
    return {'simulated_s': seconds, 'wall_s': wall, 'real_time_factor': seconds / wall}


def main() -> None:
    """Run the benchmark parts and write the results files."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--quick', action='store_true', help='one small run of each part (CI)')
    args = ap.parse_args()
    ticks, reps, hour = (300, 1, 60.0) if args.quick else (3000, 5, 3600.0)
    cost = [tick_cost(ell, rate, ticks, reps) for rate in (100.0, 500.0)
            for ell in (1.0, 10.0, 30.0, 60.0)]
    offline = offline_hour(hour)
    meta = {'date': datetime.now(UTC).strftime('%Y-%m-%d'), 'python': platform.python_version(),
            'machine': f'{platform.machine()}, {platform.node()}', 'quick': args.quick}
    results = {'meta': meta, 'tick_cost': cost, 'offline': offline}
    lines = [f'# Benchmark results ({meta["date"]}, Python {meta["python"]}, '
             f'{meta["machine"]}{", quick" if args.quick else ""})', '',
             '## Engine cost per tick, three shaped axes, two-piece smoother (median)', '',
             '| rope [m] | rate [Hz] | taps | engine [us] | dense scatter [us] | ratio |',
             '|---|---|---|---|---|---|']
    lines += [f'| {c["length_m"]:g} | {c["rate_hz"]:g} | {c["taps"]} | {c["engine_us"]:.1f} | '
              f'{c["dense_us"]:.1f} | {c["dense_us"] / c["engine_us"]:.2f} |' for c in cost]
    lines += ['', '## Offline throughput (engine only, two shaped axes, 100 Hz log)', '',
              f'{offline["simulated_s"]:g} s of commands in {offline["wall_s"]:.2f} s: '
              f'{offline["real_time_factor"]:.0f}x real time', '']
    (OUT / 'results.md').write_text('\n'.join(lines))
    (OUT / 'results.json').write_text(json.dumps(results, indent=2) + '\n')
    print('\n'.join(lines))


if __name__ == '__main__':
    main()
