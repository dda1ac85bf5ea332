"""``make bench``: engine cost against rope length (with a dense-scatter baseline, same run) and
offline throughput.  Writes bench/results.md and bench/results.json.  ``--quick`` (CI) runs each
part once on small inputs so that a broken benchmark fails CI.

The engine's tick cost (against its baseline) and the sweep's executors are medians over
interleaved repetitions; the offline speeds, identify and the long bags are single runs.  The
machine is shared and noisy, so absolute figures vary from run to run; the ratios of paired runs
are what to read.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.smoother import CommandSmoother
from vib_smoother_ros.shaping.discretize import fir_taps

OUT = Path(__file__).resolve().parent
AXES3 = ['linear.x', 'linear.y', 'angular.z']


def _config(length_m: float, rate_hz: float) -> SmootherConfig:
    return SmootherConfig.from_mapping({'cable_length_m': length_m, 'rate_hz': rate_hz,
                                        'axes': AXES3, 'max_length_m': 60.0})


class DenseScatter:
    """Baseline: the obvious scatter, every tap added into a ring for every changed input, and
    the shaped command the running sum of what falls due (as the engine keeps it)."""

    def __init__(self, taps: np.ndarray, axes: int) -> None:
        self.taps = taps
        self.ring = np.zeros((axes, 2 * taps.size))
        self.u = np.zeros(axes)
        self.y = np.zeros(axes)
        self.t = 0

    def tick(self, u: np.ndarray) -> np.ndarray:
        n = self.taps.size
        k = self.t % n
        d = u - self.u
        self.u = u.copy()
        for a in np.flatnonzero(d):
            self.ring[a, k:k + n] += d[a] * self.taps
        self.y += self.ring[:, k]
        self.ring[:, k] = 0.0
        if k == n - 1:  # fold the second half back
            self.ring[:, :n] += self.ring[:, n:]
            self.ring[:, n:] = 0.0
        self.t += 1
        return self.y.copy()


def tick_cost(length_m: float, rate_hz: float, ticks: int, reps: int) -> dict[str, float]:
    """Median microseconds per tick: engine vs dense baseline, joystick moving every tick."""
    rng = np.random.default_rng(1)
    cmds = np.cumsum(rng.normal(0, 0.002, (ticks, 6)), axis=0).clip(-1, 1)
    cfg = _config(length_m, rate_hz)
    taps = fir_taps(cfg.design('two-piece', cfg.tunings[0], length_m), rate_hz)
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


def operator_log(seconds: float, seed: int) -> np.ndarray:
    """A 100 Hz trolley command: random levels held 0.5-8 s, 30 % of them pauses."""
    n = int(seconds * 100.0)
    rng = np.random.default_rng(seed)
    segments = rng.integers(50, 800, n // 50 + 1)
    levels = rng.uniform(-1, 1, segments.size) * (rng.random(segments.size) > 0.3)
    return np.repeat(levels, segments)[:n]


def offline_hour(seconds: float) -> dict[str, float]:
    """Throughput of the engine alone over a recorded operator log at 100 Hz."""
    x = operator_log(seconds, seed=2)
    n = x.size
    eng = CommandSmoother(SmootherConfig.from_mapping({'cable_length_m': 8.0}))
    t0 = time.perf_counter()
    for k in range(n):
        stamp = k * 10_000_000
        eng.set_command(stamp, (x[k], 0.5 * x[k], 0.0, 0.0, 0.0, 0.0))
        eng.tick(stamp)
    wall = time.perf_counter() - t0
    return {'simulated_s': seconds, 'wall_s': wall, 'real_time_factor': seconds / wall}


def replay_speed(seconds: float) -> dict[str, float]:
    """Engine plus bridge-crane plant over a recorded operator log, the way replay runs them."""
    from vib_smoother_ros.engine.driver import Driver, run_commands
    from vib_smoother_ros.plants.registry import make_plant

    x = operator_log(seconds, seed=4)
    cmd = np.zeros((x.size, 6))
    cmd[:, 0] = x
    plant = make_plant('bridge_crane', {'cable_length_m': 8.0})
    driver = Driver(SmootherConfig.from_mapping({'cable_length_m': 8.0}), plant=plant)
    t0 = time.perf_counter()
    run_commands(driver, cmd)
    wall = time.perf_counter() - t0
    return {'simulated_s': seconds, 'wall_s': wall, 'real_time_factor': seconds / wall}


def _f(x: object, fmt: str = '.4f') -> str:
    return '-' if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, fmt)


def main() -> None:
    """Run every benchmark part and write the results files."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--quick', action='store_true', help='one small run of each part (CI)')
    ap.add_argument('--out', type=Path, default=OUT, help='folder for results.md/json')
    args = ap.parse_args()
    from bench import commissioning, memory, node_cost, positioning, reliability, sweeps, swing

    quick = args.quick
    ticks, reps, hour, replay_s, node_s = (
        (300, 1, 60.0, 10.0, 1.5) if quick else (3000, 5, 3600.0, 300.0, 10.0))
    started = time.perf_counter()
    cost = [tick_cost(ell, rate, ticks, reps) for rate in (100.0, 500.0)
            for ell in (1.0, 10.0, 30.0, 60.0)]
    offline = offline_hour(hour)
    rspeed = replay_speed(replay_s)
    table = swing.swing_table(quick)
    dp = swing.double_pendulum_modes(quick)
    hoist = swing.hoisting(quick)
    timing = swing.hoist_timing(quick)
    ei = positioning.ei_family(quick)
    moves = positioning.move_durations(quick)
    stops = positioning.stop_prediction(quick)
    ident_speed = commissioning.identify_speed(quick)
    tracking = commissioning.tracker_convergence(quick)
    commissioned = commissioning.commissioned(quick)
    sweep = sweeps.throughput(quick)
    long_bags = memory.long_bags(quick)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    latency = [node_cost.paired_latency(r, node_s, env) for r in (100.0, 500.0)]
    faults = reliability.run_all(env, quick)
    tick_pub = node_cost.tick_to_publish(500 if quick else 5000)
    meta = {'date': datetime.now(UTC).strftime('%Y-%m-%d'), 'python': platform.python_version(),
            'machine': f'{platform.machine()}, {os.cpu_count()} cores', 'quick': quick,
            'seconds': time.perf_counter() - started}
    results = {'meta': meta, 'tick_cost': cost, 'offline': offline, 'replay': rspeed,
               'swing': table, 'double_pendulum': dp, 'hoisting': hoist, 'hoist_timing': timing,
               'latency': latency, 'tick_to_publish': tick_pub, 'ei_family': ei, 'moves': moves,
               'stop_prediction': stops, 'reliability': faults, 'identify_speed': ident_speed,
               'tracking': tracking, 'commissioned': commissioned, 'sweep': sweep,
               'long_bags': long_bags}
    lines = [f'# Benchmark results ({meta["date"]}, Python {meta["python"]}, {meta["machine"]}'
             f'{", quick" if quick else ""}; {meta["seconds"]:.0f} s)', '']
    lines += ['## 1. Swing removed per second of delay', '',
              'Closed loop (engine + simulated plant), filters tuned to the plant\'s lowest mode at '
              'the design point; "length" is the actual model parameter (cable, tank length, link '
              'frequency) over the design one. Residual and '
              'peak swing in rad; "ramp" is the residual of a trapezoidal acceleration ramp '
              '(nav2-style velocity smoother) with the same added delay.', '',
              '| case | profile | length | filter | residual | peak | move [s] | delay [s] | '
              'removed | removed per s | ramp, same delay |', '|---|---|---|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["case"]} | {r["profile"]} | {r["length_scale"]:g} | {r["filter"]} | '
              f'{_f(r["residual"])} | {_f(r["peak"])} | {_f(r["move_s"], ".2f")} | '
              f'{_f(r["delay_s"], ".2f")} | {_f(100 * r["removed"], ".1f")} % | '
              f'{_f(100 * r["removed_per_s"], ".1f")} %/s | {_f(r["ramp_residual"])} |'
              for r in table]
    lines += ['', '### Double pendulum: two-mode forms and the second mode', '',
              '| variant | residual [rad] | delay [s] | mode-2 amplitude [rad] |', '|---|---|---|---|']
    lines += [f'| {r["variant"]} | {_f(r["residual"])} | {_f(r["delay_s"], ".2f")} | '
              f'{_f(r["mode2_amplitude"], ".5f")} |' for r in dp]
    lines += ['', '### Hoisting during travel: distance kept, live retune against a frozen kernel',
              '', 'Bridge crane (planar), 0.8 m/s for an 8 m move while the hoist shortens the '
              'cable 9 m -> 4 m; live = retuned from the plant\'s cable with conserve_distance, '
              'uncorrected = retuned without it, look-ahead = live with hoist_axis linear.z '
              '(docs/theory.md 4.6), frozen = the kernel of 9 m throughout.', '',
              '| filter | hoist | commanded [m] | live [m] | uncorrected [m] | look-ahead [m] | '
              'frozen [m] | residual live [rad] | uncorrected [rad] | look-ahead [rad] | '
              'frozen [rad] | live / frozen | look-ahead / frozen |',
              '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["filter"]} | {r["hoist"]} | {r["commanded_m"]:g} | {r["live_m"]:.4f} | '
              f'{r["uncorrected_m"]:.4f} | {r["look_ahead_m"]:.4f} | {r["frozen_m"]:.4f} | '
              f'{_f(r["live"])} | {_f(r["uncorrected"])} | {_f(r["look_ahead"])} | '
              f'{_f(r["frozen"])} | {_f(r["ratio"], ".2f")} | '
              f'{_f(r["look_ahead_ratio"], ".2f")} |' for r in hoist]
    lines += ['', '### Hoisting: live against frozen over the hoist\'s timing', '',
              'The same move with the 9 m -> 4 m hoist in 5 s or 2.5 s, starting at each of '
              f'{", ".join(f"{s:g}" for s in swing.HOIST_STARTS_S)} s (the move accelerates at '
              '1-2.6 s and stops from 11 s): in how many the live residual is no larger than the '
              'frozen kernel\'s, the median and worst ratio, and the mean residuals; live, and '
              'with the look-ahead.', '',
              '| filter | hoist [s] | live no larger | median live / frozen | worst | '
              'look-ahead no larger | median look-ahead / frozen | worst | mean live [rad] | '
              'mean look-ahead [rad] | mean frozen [rad] |',
              '|---|---|---|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["filter"]} | {r["hoist_s"]:g} | {r["live_wins"]} of {r["timings"]} | '
              f'{r["median_ratio"]:.2f} | {r["worst_ratio"]:.2f} | '
              f'{r["look_ahead_wins"]} of {r["timings"]} | {r["look_ahead_median"]:.2f} | '
              f'{r["look_ahead_worst"]:.2f} | {_f(r["mean_live"])} | '
              f'{_f(r["mean_look_ahead"])} | {_f(r["mean_frozen"])} |' for r in timing]
    lines += ['', '### EI family against the curve fits', '',
              'Peak V over the 5 % band of each reference fit (Klipper\'s tables; Huang\'s printed '
              'EI fit), the fit\'s own peak there and the design\'s.', '',
              '| shaper | damping | fit | fit band | fit peak | ours |', '|---|---|---|---|---|---|']
    lines += [f'| {r["shaper"]} | {r["damping"]:g} | {r["fit"]} | {r["band_lo"]:.4f} - '
              f'{r["band_hi"]:.4f} | {100 * r["fit_peak"]:.2f} % | {100 * r["ours_peak"]:.2f} % |'
              for r in ei]
    lines += ['', '### Target moves (vib-smoother move) against the time-optimal trapezoid plus the '
              'kernel', '', '| distance [m] | shaper | cable [m] | vmax | amax | travelled [m] | '
              'duration [s] | trapezoid [s] | kernel [s] |', '|---|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["distance"]:g} | {r["shaper"]} | {r["cable_m"]:g} | {r["vmax"]:g} | '
              f'{r["amax"]:g} | {r["distance_m"]:.6f} | {r["duration_s"]:.2f} | '
              f'{r["trapezoid_s"]:.2f} | {r["kernel_s"]:.2f} |' for r in moves]
    lines += ['', '### Stop prediction against the travel after a release', '',
              'Bridge crane, 8 m, 0.8 m/s, released at t; stop_distance at the last tick before '
              'the release against the integral of the commands sent afterwards, and against the '
              'trolley\'s travel (which adds its drive\'s lag, time constant x velocity).', '',
              '| shaper | release [s] | predicted [m] | commanded [m] | error [mm] | trolley [m] | '
              'drive lag [mm] |', '|---|---|---|---|---|---|---|']
    lines += [f'| {r["shaper"]} | {r["release_s"]:g} | {r["predicted_m"]:.4f} | '
              f'{r["commanded_m"]:.4f} | {r["command_error_mm"]:.1e} | {r["travelled_m"]:.4f} | '
              f'{r["drive_lag_mm"]:.1f} |' for r in stops]
    lines += ['', '### Commissioned: short shapers tuned by identify', '',
              'identify on a simulated commissioning recording (two cable lengths, 0.005 rad '
              'swing noise, the hook offset hidden), then ZV and MZV with tuning pendulum and the '
              'identified rigging_offset_m and the hoist named (hoist_axis linear.z: the '
              'look-ahead), against unshaped, against the same shapers told no offset, and '
              'against them without the look-ahead; share = residual / unshaped residual.', '',
              '| case | move | shaper | offset found / true [m] | unshaped [rad] | commissioned '
              '[rad] | share | no offset [rad] | share | no look-ahead [rad] | share |',
              '|---|---|---|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["case"]} | {r["move"]} | {r["shaper"]} | {r["identified_offset_m"]:.3f} / '
              f'{r["true_offset_m"]:g} | {_f(r["unshaped"])} | {_f(r["commissioned"], ".5f")} | '
              f'{100 * r["commissioned_share"]:.2f} % | {_f(r["no_offset"], ".5f")} | '
              f'{100 * r["no_offset_share"]:.2f} % | {_f(r["no_look_ahead"], ".5f")} | '
              f'{100 * r["no_look_ahead_share"]:.2f} % |' for r in commissioned]
    lines += ['', f'identify on {ident_speed["bag_hours"]:.2f} h of bag: '
              f'{ident_speed["wall_s"]:.1f} s ({ident_speed["segments"]} segments).', '',
              'Live tracker (tuning: measured), 0.05 rad of free swing with 0.005 rad rms noise: '
              'periods until an estimate within 1 % is accepted.', '',
              '| frequency [Hz] | damping | rate [Hz] | periods | final error |',
              '|---|---|---|---|---|']
    lines += [f'| {r["frequency_hz"]:g} | {r["damping"]:g} | {r["rate_hz"]:g} | '
              f'{r["periods"]:.2f} | {100 * r["final_error"]:.3f} % |' for r in tracking]
    lines += ['', '## 2. Node cost (paired: smoother_node in bypass and a plain timer relay, '
              'running at the same time)', '',
              '| rate | smoother median / p90 [us] | relay median / p90 [us] | ratio of medians | '
              'smoother CPU [% core] | relay CPU [% core] | smoother RSS [MB] | relay RSS [MB] |',
              '|---|---|---|---|---|---|---|---|']
    for r in latency:
        s, b = r['smoother'], r['relay']
        lines.append(f'| {r["rate_hz"]:g} Hz | {s["median_us"]:.0f} / {s["p90_us"]:.0f} | '
                     f'{b["median_us"]:.0f} / {b["p90_us"]:.0f} | {r["ratio_median"]:.2f} | '
                     f'{s["cpu_percent"]:.1f} | {b["cpu_percent"]:.1f} | {s["rss_mb"]:.0f} | '
                     f'{b["rss_mb"]:.0f} |')
    lines += ['', f'Timer callback entry to publish, three shaped axes at 500 Hz, 60 m rope '
              f'(in-process): median {tick_pub["median_us"]:.0f} us, p90 '
              f'{tick_pub["p90_us"]:.0f} us.', '',
              '## 3. Engine cost per tick against rope length (three shaped axes, two-piece; '
              'dense scatter = every tap scattered, the obvious implementation)', '',
              '| rope [m] | rate [Hz] | taps | engine [us] | dense scatter [us] | ratio |',
              '|---|---|---|---|---|---|']
    lines += [f'| {c["length_m"]:g} | {c["rate_hz"]:g} | {c["taps"]} | {c["engine_us"]:.1f} | '
              f'{c["dense_us"]:.1f} | {c["dense_us"] / c["engine_us"]:.2f} |' for c in cost]
    lines += ['', '## 4. Offline speed', '',
              f'- Engine alone, {offline["simulated_s"]:g} s of 100 Hz commands (two shaped axes): '
              f'{offline["wall_s"]:.2f} s, {offline["real_time_factor"]:.0f}x real time.',
              f'- Engine + bridge-crane plant (RK4, 5 ms substeps), {rspeed["simulated_s"]:g} s of '
              f'commands: {rspeed["wall_s"]:.2f} s, {rspeed["real_time_factor"]:.0f}x real time.',
              '', f'Sweep ({sweep["bags"]} fixture bags x {sweep["combinations"]} combinations, '
              'bridge-crane plant; medians of interleaved repetitions):', '',
              '| executor | runs | wall [s] | runs/s | speed-up over inline | same figures |',
              '|---|---|---|---|---|---|']
    lines += [f'| {r["executor"]} | {r["runs"]} | {r["wall_s"]:.1f} | {r["runs_per_s"]:.2f} | '
              f'{r["speedup"]:.2f} | {"yes" if r["identical"] else "NO"} |'
              for r in sweep['rows']]
    lines += ['', 'Long bags through the command line (random teleoperation, bridge-crane config; '
              'each command its own process; peak resident memory of that process):', '',
              '| bag | replay --plant bridge_crane [s] | x real time | peak [MB] | report [s] | '
              'peak [MB] | report --json [s] | peak [MB] |', '|---|---|---|---|---|---|---|---|']
    lines += [f'| {r["bag_s"] / 60:g} min | {r["replay_s"]:.1f} | '
              f'{r["replay_real_time_factor"]:.0f} | {r["replay_mb"]:.0f} | {r["report_s"]:.1f} | '
              f'{r["report_mb"]:.0f} | {r["report_json_s"]:.1f} | {r["report_json_mb"]:.0f} |'
              for r in long_bags]
    lines += ['']
    est, fl, so, cj = (faults[k] for k in ('estop', 'flood', 'soak', 'clock_jump'))
    lines += ['## 5. Reliability (a real smoother_node process, probed over DDS)', '',
              f'- E-stop latency (publish to the first zero received), moving at 0.8 m/s, '
              f'{est["reps"]} times: median {est["median_ms"]:.2f} ms, max {est["max_ms"]:.2f} ms.',
              f'- A {fl["lengths_per_s"]:.0f} Hz stream of changing cable lengths: '
              f'{fl["diagnostics_per_s"]:.2f} diagnostics/s; node CPU {fl["cpu_percent"]:.0f} % '
              f'of a core.',
              f'- Soak at 500 Hz, random commands at 50 Hz and lengths at 10 Hz for '
              f'{so["seconds"]:.0f} s: resident memory {so["rss_start_mb"]:.1f} -> '
              f'{so["rss_end_mb"]:.1f} MB ({so["growth_mb"]:+.2f} MB) after warm-up; output '
              f'{so["output_rate_hz"]:.0f} Hz.',
              f'- /clock jumps back 10 s while moving at {cj["moving_mps"]:g} m/s (use_sim_time): '
              f'{"stopped" if cj["stopped"] else "NOT stopped"} in {cj["stop_s"]:.2f} s of sim '
              f'time, largest change per tick {cj["max_step_mps"]:.4f} m/s.', '']
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / 'results.md').write_text('\n'.join(lines))
    (args.out / 'results.json').write_text(json.dumps(results, indent=2, default=float) + '\n')
    print('\n'.join(lines))


if __name__ == '__main__':
    main()
