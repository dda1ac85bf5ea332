"""Twist <-> 6-vector in Twist order (linear x y z, angular x y z)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from geometry_msgs.msg import Twist, Vector3

if TYPE_CHECKING:
    from collections.abc import Sequence


def twist_to_vector(msg: Twist) -> list[float]:
    """The six components of a Twist."""
    lin, ang = msg.linear, msg.angular
    return [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]


def vector_to_twist(v: Sequence[float]) -> Twist:
    """A Twist from six components (floats; numpy scalars are converted)."""
    return Twist(linear=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
                 angular=Vector3(x=float(v[3]), y=float(v[4]), z=float(v[5])))
