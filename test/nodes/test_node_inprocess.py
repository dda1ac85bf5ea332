"""smoother_node in-process with real rclpy: tick catch-up and the fault path."""

import rclpy

from vib_smoother_ros.nodes.smoother_node import SmootherNode


def make_node(domain):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    return ctx, SmootherNode(context=ctx)


def test_engine_fault_ramps_the_last_output_to_zero(domain):
    """If the engine raised, the node publishes its last output ramped toward zero at the
    acceleration limit -- never silence, never a step (fault injection)."""
    ctx, node = make_node(domain)
    try:
        sent = []
        node._publish = sent.append
        node._last_out = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0]

        def broken(_now):
            raise RuntimeError('injected')
        node._smoother.tick = broken
        for _ in range(100):
            node._on_tick()
        xs = [v[0] for v in sent]
        step = node._smoother.config.max_acceleration[0] / node._smoother.config.rate_hz
        assert xs[0] == 0.3 - step
        assert all(abs(a - b) <= step + 1e-15 for a, b in zip([0.3, *xs], xs, strict=False))
        assert xs[-1] == 0.0
    finally:
        node.destroy_node()
        ctx.try_shutdown()


def test_late_timer_callbacks_run_the_missed_ticks(domain):
    """A callback 3.5 periods late runs 3 missed ticks plus its own and reports them."""
    ctx, node = make_node(domain)
    try:
        calls = []
        real_tick = node._smoother.tick
        node._smoother.tick = lambda now: calls.append(now) or real_tick(now)
        node._publish = lambda _v: None
        clock = [1_000_000_000]
        node._now_ns = lambda: clock[0]
        node._on_tick()
        clock[0] += int(3.5 * node._period_ns) + node._period_ns
        node._on_tick()
        assert len(calls) == 1 + 4
        assert node._late_ticks == 3
        clock[0] += 100 * node._period_ns  # a clock jump: no catching up
        node._on_tick()
        assert len(calls) == 6
        assert node._clock_jumps == 1
    finally:
        node.destroy_node()
        ctx.try_shutdown()
