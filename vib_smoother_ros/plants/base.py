r"""What every simulated plant shares: the protocol, the drive model and the integrator.

Frames follow REP 103: x forward, y left, z up; a positive ``linear.z`` command hoists (shortens
the cable).  Commands are the 6-vector of a Twist (linear x y z, angular x y z) [m/s, rad/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable

    from vib_smoother_ros.shaping.kernels import FloatArray

G = 9.81  # [m/s^2]


@dataclass(frozen=True, slots=True)
class VelocityDrive:
    r"""A drive that tracks a velocity command: first-order lag with an acceleration limit.

    :math:`\dot v = \mathrm{clip}((v_{cmd} - v)/\tau, -a_{max}, a_{max})`.

    Parameters
    ----------
    time_constant_s : float
        Velocity-loop time constant :math:`\tau` [s], > 0.
    max_acceleration : float
        Acceleration limit of the drive [m/s^2 or rad/s^2], > 0.
    """

    time_constant_s: float = 0.05
    max_acceleration: float = 5.0

    def acceleration(self, command: float, velocity: float) -> float:
        """Drive acceleration [unit/s^2] for a velocity command and the present velocity."""
        a = (command - velocity) / self.time_constant_s
        return min(max(a, -self.max_acceleration), self.max_acceleration)


class Plant(Protocol):
    """A simulated machine driven by the velocity command the drive would get."""

    name: str
    state_labels: tuple[str, ...]

    def initial_state(self) -> FloatArray:
        """State at rest in its configured pose."""
        ...

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """State derivative under a 6-vector velocity command."""
        ...

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Named outputs: positions, swing angles and rates [rad, rad/s], cable lengths [m]."""
        ...

    def swing(self, x: FloatArray) -> float:
        """The scalar swing measure the metrics use [rad, or m for a link's tip deflection]."""
        ...

    def energy(self, x: FloatArray) -> float:
        """Mechanical energy of the swinging part [J, or per unit modal mass]."""
        ...


def require_positive(params: object, names: tuple[str, ...]) -> None:
    """Raise ValueError naming the first of ``names`` that is not a positive finite number."""
    for name in names:
        v = getattr(params, name)
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f'{name} must be positive, got {v}')


def rk4_step(f: Callable[[float, FloatArray], FloatArray], t: float, x: FloatArray, h: float
             ) -> FloatArray:
    """One classical Runge-Kutta step of size ``h`` [s] (local error O(h^5))."""
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def modes(plant: Plant, x: FloatArray | None = None, eps: float = 1e-6
          ) -> list[tuple[float, float]]:
    r"""Oscillatory modes ``[(frequency_hz, damping_ratio), ...]`` of the plant linearised at rest.

    Numerical Jacobian of ``rhs`` at ``x`` (default: the initial state) under zero command; each
    complex pair :math:`\lambda` gives :math:`\omega = |\lambda|`,
    :math:`\zeta = -\mathrm{Re}\lambda/|\lambda|` (Huang 2023, section 1.4).  Constraint
    stabilisation and drive lags give real eigenvalues and are left out.
    """
    x0 = plant.initial_state() if x is None else np.asarray(x, dtype=np.float64)
    u = np.zeros(6)
    n = x0.size
    jac = np.empty((n, n))
    for i in range(n):
        dx = np.zeros(n)
        dx[i] = eps * max(1.0, abs(x0[i]))
        jac[:, i] = (plant.rhs(0.0, x0 + dx, u) - plant.rhs(0.0, x0 - dx, u)) / (2 * dx[i])
    lam = np.linalg.eigvals(jac)
    # oscillatory pairs only; drift modes slower than 1e-3 rad/s (slow outer loops) are left out
    osc = lam[(lam.imag > 1e-6) & (np.abs(lam.imag) > 1e-3 * np.abs(lam)) & (np.abs(lam) > 1e-3)]
    out = sorted((abs(v) / (2 * math.pi), -v.real / abs(v)) for v in osc)
    merged: list[tuple[float, float]] = []
    for f, z in out:  # symmetric planes (x and y) give the same mode twice
        if not merged or abs(f - merged[-1][0]) > 1e-6 * f:
            merged.append((float(f), float(z)))
    return merged
