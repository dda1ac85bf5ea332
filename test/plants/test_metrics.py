"""The figures of one move (plants/metrics.py) on a hand-built command, against their definitions:
rest is the first zero after the last motion, the delay runs from the operator's release to it,
the coast is the travel after that release, and a swing that never passes the tolerance has
settled at once (each assertion fails for a mutation the review of 2026-12-21 made survive)."""

import numpy as np
import pytest

from vib_smoother_ros.plants.metrics import SETTLE_TOLERANCE, move_metrics


def test_a_hand_built_move_gives_its_defined_figures():
    t = np.round(np.arange(0.0, 10.0, 0.1), 10)
    cmd = np.where((t >= 1.0 - 1e-9) & (t < 5.0 - 1e-9), 1.0, 0.0)  # 1.0 .. 4.9 s at 1 m/s
    swing = np.full(t.size, 0.2 * SETTLE_TOLERANCE)
    m = move_metrics(t, cmd, t, swing, operator_end_s=3.0)
    assert m.start_s == pytest.approx(1.0)
    assert m.rest_s == pytest.approx(5.0)  # the first zero, not the last non-zero sample
    assert m.delay_s == pytest.approx(2.0)
    assert m.distance_m == pytest.approx(4.0)
    assert m.stop_distance_m == pytest.approx(2.0)  # after the release only, not the travel
    assert m.stop_distance_m < m.distance_m
    assert m.settle_s == 0.0  # never above the tolerance: settled at rest
    assert m.residual_swing_rad == pytest.approx(0.2 * SETTLE_TOLERANCE)
