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


def test_acceleration_and_jerk_are_the_main_axis_and_it_is_the_one_that_went_furthest():
    """A review (2026-12-22): the peak acceleration and jerk came from every axis together, so
    an unshaped hoist stepping beside a smooth trolley move gave that move the hoist's jerk
    (28.6 m/s³ against 0.05) and a tower crane mixed rad with m; and the main axis was the
    one with the largest net travel, so a turn there and back lost to a small drift."""
    t = np.round(np.arange(0.0, 10.0, 0.1), 10)
    trolley = 0.5 * (np.clip(t - 1.0, 0.0, 1.0) - np.clip(t - 6.0, 0.0, 1.0))  # 0.5 m/s²
    hoist = np.where((t >= 2.0) & (t < 4.0), 0.3, 0.0)  # steps: 3 m/s² for one sample
    cmd = np.zeros((t.size, 6))
    cmd[:, 0], cmd[:, 2] = trolley, hoist
    m = move_metrics(t, cmd, t, np.zeros(t.size))
    assert m.main_axis == 0
    assert m.peak_acceleration == pytest.approx(0.5)  # the trolley's ramps (1.33 with the hoist)
    assert m.peak_jerk == pytest.approx(5.0)  # where they begin and end, trolley only
    turn = np.zeros((t.size, 6))
    turn[:, 5] = np.where((t >= 1.0) & (t < 2.0), 1.0, 0.0) - np.where((t >= 3.0) & (t < 4.0),
                                                                       1.0, 0.0)
    turn[:, 0] = np.where((t >= 1.0) & (t < 4.0), 0.01, 0.0)  # a small drift of 3 cm
    m = move_metrics(t, turn, t, np.zeros(t.size))
    assert m.main_axis == 5  # went 2 rad in all, back where it began
