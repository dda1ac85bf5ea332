"""Facts every layer shares: array aliases, the Twist axis order and time units (numpy only)."""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

AXES: Final = ('linear.x', 'linear.y', 'linear.z', 'angular.x', 'angular.y', 'angular.z')
"""The six components of a geometry_msgs/Twist, in the order every 6-vector here uses."""


def axis_unit(axis: int) -> str:
    """The unit of a distance along Twist axis ``axis``: m, or rad for a turning axis."""
    return 'rad' if axis >= 3 else 'm'

NS_PER_S: Final = 1_000_000_000
MAX_GAP_S: Final = 600.0
"""Default longest gap [s] between input messages or log rows: a longer one (a wild stamp, a log
in nanoseconds) is refused rather than ticked through (``--max-gap``)."""
G: Final = 9.81
"""Gravitational acceleration [m/s^2], as in the book's examples."""
