"""Reliability figures against a real smoother_node process: e-stop latency, diagnostics under a
1 kHz length flood, memory over a soak at 500 Hz, and the response to a backwards /clock.

Each part starts its own node on the caller's ROS domain (loopback only) and probes it from this
process over DDS, as a drive and an operator would.
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time
from typing import TYPE_CHECKING, Any, Final

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, Float64

from bench.node_cost import BIN, _cpu_s, _rss_mb

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Probe:
    """A node in a private context: publishers, recorders and a spin helper."""

    def __init__(self) -> None:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = Node('bench_reliability', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            self.ex.spin_once(timeout_sec=max(0.0, min(0.005, end - time.perf_counter())))

    def until(self, pred: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and not pred():
            self.ex.spin_once(timeout_sec=0.005)
        return pred()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


@contextlib.contextmanager
def smoother(env: dict[str, str], *params: str) -> Iterator[tuple[subprocess.Popen[bytes], Probe]]:
    """A smoother_node process with ``-p`` params and a probe; both ended afterwards."""
    args = [a for p in params for a in ('-p', p)]
    proc = subprocess.Popen([str(BIN / 'smoother_node'), '--ros-args', *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    probe = Probe()
    try:
        yield proc, probe
    finally:
        probe.close()
        for grace in (0.5, 15.0):  # a second SIGINT cuts a shaped stop on exit short
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=grace)
                break
            except subprocess.TimeoutExpired:
                pass
        else:
            proc.kill()


def _wait_output(probe: Probe, out: list[Any], pub: Any) -> None:
    if not probe.until(lambda: pub.get_subscription_count() > 0 and len(out) > 5, 20.0):
        raise RuntimeError('smoother_node did not come up')


def estop_latency(env: dict[str, str], reps: int) -> dict[str, float]:
    """Moving at 0.8 m/s, e-stop true: time from publish to the first zero output received."""
    with smoother(env, 'cable_length_m:=1.0', 'rate_hz:=100.0') as (_, probe):
        out: list[tuple[float, float]] = []
        probe.node.create_subscription(Twist, 'cmd_vel_smoothed',
                                       lambda m: out.append((time.perf_counter(), m.linear.x)),
                                       RELIABLE)
        cmd = probe.node.create_publisher(Twist, 'cmd_vel', RELIABLE)
        estop = probe.node.create_publisher(Bool, 'estop', LATCHED)
        _wait_output(probe, out, cmd)
        lat = []
        move, zero = Twist(), Twist()
        move.linear.x = 0.8
        for _ in range(reps):
            estop.publish(Bool(data=False))
            for m in (zero, move):
                cmd.publish(m)
                probe.spin(0.05)
            end = time.monotonic() + 10
            while time.monotonic() < end and not (out and out[-1][1] > 0.3):
                cmd.publish(move)
                probe.spin(0.02)
            n = len(out)
            t0 = time.perf_counter()
            estop.publish(Bool(data=True))
            probe.until(lambda n=n: any(x == 0.0 for _, x in out[n:]), 5.0)
            lat.append(next(t for t, x in out[n:] if x == 0.0) - t0)
        ms = np.array(lat) * 1e3
        return {'reps': reps, 'median_ms': float(np.median(ms)), 'max_ms': float(ms.max())}


def diagnostics_flood(env: dict[str, str], seconds: float) -> dict[str, float]:
    """A 1 kHz stream of changing cable lengths: /diagnostics per second and the node's CPU."""
    with smoother(env, 'cable_length_m:=5.0', 'rate_hz:=100.0') as (proc, probe):
        diag: list[float] = []
        out: list[Any] = []
        probe.node.create_subscription(DiagnosticArray, '/diagnostics',
                                       lambda _m: diag.append(time.perf_counter()), RELIABLE)
        probe.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
        length = probe.node.create_publisher(Float64, 'cable_length', 10)
        _wait_output(probe, out, length)
        probe.spin(1.0)
        n0, cpu0, t0 = len(diag), _cpu_s(proc.pid), time.perf_counter()
        k = 0
        while time.perf_counter() - t0 < seconds:
            k += 1
            length.publish(Float64(data=5.0 + 0.5 * np.sin(k * 1e-3)))
            probe.spin(0.001)
        wall = time.perf_counter() - t0
        return {'lengths_per_s': k / wall, 'diagnostics_per_s': (len(diag) - n0) / wall,
                'cpu_percent': 100 * (_cpu_s(proc.pid) - cpu0) / wall}


def soak(env: dict[str, str], seconds: float) -> dict[str, float]:
    """500 Hz, random commands at 50 Hz and lengths at 10 Hz: resident memory over the soak."""
    with smoother(env, 'cable_length_m:=5.0', 'rate_hz:=500.0') as (proc, probe):
        out: list[Any] = []
        probe.node.create_subscription(Twist, 'cmd_vel_smoothed', lambda _m: out.append(1),
                                       RELIABLE)
        cmd = probe.node.create_publisher(Twist, 'cmd_vel', RELIABLE)
        length = probe.node.create_publisher(Float64, 'cable_length', 10)
        _wait_output(probe, out, cmd)
        rng = np.random.default_rng(7)
        t0 = time.perf_counter()
        warm = t0 + min(10.0, seconds / 4)
        rss0 = None
        k = 0
        while time.perf_counter() - t0 < seconds:
            k += 1
            m = Twist()
            m.linear.x = float(rng.uniform(-1, 1))
            cmd.publish(m)
            if k % 5 == 0:
                length.publish(Float64(data=float(rng.uniform(3, 8))))
            probe.spin(0.02)
            if rss0 is None and time.perf_counter() > warm:
                rss0, n0, tw = _rss_mb(proc.pid), len(out), time.perf_counter()
        rss1 = _rss_mb(proc.pid)
        return {'seconds': seconds, 'rss_start_mb': rss0, 'rss_end_mb': rss1,
                'growth_mb': rss1 - rss0,
                'output_rate_hz': (len(out) - n0) / (time.perf_counter() - tw)}


SIM_SPEED: Final = 2.0
"""The backwards-clock run's /clock advances this many times faster than the wall clock: the
node ticks on sim time, so the figures are those of a real-time clock, in half the wait."""


def clock_jump(env: dict[str, str]) -> dict[str, float]:
    """use_sim_time, moving at 0.8 m/s, /clock jumps back 10 s: sim time from the jump until the
    output is zero, against the kernel's duration (a shaped stop takes about the kernel)."""
    with smoother(env, 'use_sim_time:=true', 'cable_length_m:=1.0',
                  'length_timeout_s:=0.0') as (_, probe):
        out: list[float] = []
        probe.node.create_subscription(Twist, 'cmd_vel_smoothed',
                                       lambda m: out.append(m.linear.x), RELIABLE)
        cmd = probe.node.create_publisher(Twist, 'cmd_vel', RELIABLE)
        clock = probe.node.create_publisher(Clock, '/clock', 10)
        ns = [100_000_000_000]

        def run(seconds: float, vx: float) -> None:  # sim seconds, SIM_SPEED times the wall's
            for _ in range(int(seconds / 0.01)):
                ns[0] += 10_000_000
                c = Clock()
                c.clock.sec, c.clock.nanosec = divmod(ns[0], 1_000_000_000)
                clock.publish(c)
                m = Twist()
                m.linear.x = vx
                cmd.publish(m)
                probe.spin(0.01 / SIM_SPEED)

        end = time.monotonic() + 20
        while time.monotonic() < end and not out:
            run(0.1, 0.0)
        run(6.0, 0.8)
        moving = out[-1]
        ns[0] -= 10_000_000_000
        n = len(out)
        run(8.0, 0.0)
        after = np.array(out[n:])
        stop_ticks = int(np.flatnonzero(after != 0.0)[-1]) + 1 if np.any(after != 0.0) else 0
        return {'moving_mps': moving, 'stopped': bool(after[-1] == 0.0),
                'stop_s': stop_ticks * 0.01,
                'max_step_mps': float(np.abs(np.diff(np.r_[moving, after])).max())}


def run_all(env: dict[str, str], quick: bool) -> dict[str, Any]:
    """Every reliability part, small in quick mode."""
    return {'estop': estop_latency(env, 3 if quick else 20),
            'flood': diagnostics_flood(env, 2.0 if quick else 10.0),
            'soak': soak(env, 4.0 if quick else 300.0),
            'clock_jump': clock_jump(env)}


if __name__ == '__main__':
    import json
    import os
    print(json.dumps(run_all(dict(os.environ), '--quick' in sys.argv), indent=2))
