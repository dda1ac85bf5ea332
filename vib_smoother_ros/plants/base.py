r"""What every simulated plant shares: the protocol, the drive model and the integrator.

Frames follow REP 103: x forward, y left, z up; a positive ``linear.z`` command hoists (shortens
the cable).  Commands are the 6-vector of a Twist (linear x y z, angular x y z) [m/s, rad/s].

**The swing measure** (one definition, used by the closed-loop tests, the benchmarks and the bag
reports alike, :func:`swing_of`): for a load on a cable, the angle from the downward vertical of
the line from the suspension point to the load's centre of mass (the payload, for a double
pendulum or a slung beam), :math:`\arctan\sqrt{\tan^2\theta_x + \tan^2\theta_y}` with
:math:`\theta_x, \theta_y` the ``swing_x``/``swing_y`` joints; for a flexible link, the tip
deflection [m]; for a tank, the free-surface elevation at the wall [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final, NamedTuple, Protocol

import numpy as np

from vib_smoother_ros.params import check, param
from vib_smoother_ros.plants import kernels
from vib_smoother_ros.plants.kernels import BAUMGARTE_PER_S

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping

    from vib_smoother_ros.types import FloatArray

Joints = dict[str, tuple[float, float]]  # joint name -> (position, velocity)


def swing_unit(names: Iterable[str]) -> str:
    """The unit of :func:`swing_of` for joints of these names: rad for a pendulum angle, m for
    a link's tip deflection or a tank's wall elevation."""
    return 'rad' if 'swing_x' in names else 'm'


def swing_of(positions: Mapping[str, float]) -> float:
    """The swing measure (module docstring) from joint positions by name.

    Raises
    ------
    KeyError
        When the joints carry no swing (no ``swing_x``, ``tip_deflection`` or
        ``wall_elevation``).
    """
    for key in ('tip_deflection', 'wall_elevation'):
        if key in positions:
            return abs(positions[key])
    tx = math.tan(positions['swing_x'])
    ty = math.tan(positions.get('swing_y', 0.0))
    return math.atan(math.hypot(tx, ty))


def angle_and_rate(r: FloatArray, rd: FloatArray, k: int) -> tuple[float, float]:
    """Angle atan2(r_k, -r_z) of a vector from the downward vertical, and its rate."""
    h2 = r[k] * r[k] + r[2] * r[2]
    return (math.atan2(r[k], -r[2]),
            (rd[k] * -r[2] + r[k] * rd[2]) / h2 if h2 > 0.0 else 0.0)


@dataclass(frozen=True, slots=True)
class DriveParams:
    """Parameters of the velocity drives a plant's axes move through (mixed into each plant's;
    the drive law is :func:`~.kernels.drive_acceleration`)."""

    drive_time_constant_s: float = param(0.05, 'velocity-loop time constant of the drives [s]',
                                         lo=1e-4, hi=10.0)
    drive_max_acceleration: float = param(5.0, 'acceleration limit of the drives '
                                          '[m/s^2 or rad/s^2]', lo=1e-3, hi=1000.0)

    def __post_init__(self) -> None:
        check(self)


def check_above_stop(cable_length_m: float, min_cable_m: float) -> None:
    """Refuse a cable that starts at or past the hoist's top stop (no longer than ``min_cable_m``).

    A load hung there is outside the model: the hoist law switches to braking at the stop
    (:func:`~.kernels.hoist_acceleration`), a switch the Jacobian of :func:`stable_step_s` reads
    as an eigenvalue of 10^6/s, and the simulation would crawl in sub-microsecond steps.

    Raises
    ------
    ValueError
        If ``cable_length_m <= min_cable_m``.
    """
    if cable_length_m <= min_cable_m:
        raise ValueError(f'cable_length_m ({cable_length_m:g} m) must be longer than '
                         f"min_cable_m ({min_cable_m:g} m), the hoist's top stop")


class Plant(Protocol):
    """A simulated machine driven by the velocity command the drive would get.

    Its equations are compiled (:mod:`.kernels`): ``kernel`` holds the constants its compiled
    right-hand side takes, and :func:`~.simulate.step` advances it in machine code.
    """

    name: str
    state_labels: tuple[str, ...]
    kernel: NamedTuple

    def initial_state(self) -> FloatArray:
        """State at rest in its configured pose."""
        ...

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """State derivative under a 6-vector velocity command."""
        ...

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Joint positions and rates by name (drives, swing angles, modal coordinates)."""
        ...

    def cable_length(self, x: FloatArray) -> float | None:
        """The hoist cable's length [m], None for plants without one."""
        ...

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """Position of the load's centre of mass in the world frame [m], None if there is none."""
        ...

    def swing(self, x: FloatArray) -> float:
        """The swing measure (module docstring) [rad, or m]."""
        ...

    def energy(self, x: FloatArray) -> float:
        """Mechanical energy of the swinging part [J, or per unit modal mass]."""
        ...


class Compiled:
    """Mixin of the plants: ``rhs`` from the compiled right-hand side of ``kernel``."""

    kernel: NamedTuple

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """State derivative under a 6-vector velocity command (:func:`.kernels.rhs`)."""
        return kernels.rhs(t_s, np.asarray(x, dtype=np.float64),
                           np.asarray(command, dtype=np.float64), self.kernel)


@dataclass(frozen=True, slots=True)
class Modes:
    """A plant's linearised modes: oscillatory ``(frequency_hz, damping_ratio)`` pairs sorted by
    frequency, and the decay rates [1/s] of its real (non-oscillating) modes, slowest first."""

    oscillatory: list[tuple[float, float]]
    real: list[float]

    @property
    def lowest_hz(self) -> float:
        """Frequency of the lowest oscillatory mode [Hz]."""
        return self.oscillatory[0][0]


def _jacobian(plant: Plant, x: FloatArray | None, eps: float) -> FloatArray:
    """Central-difference Jacobian of ``rhs`` at ``x`` (default: the initial state), no command."""
    x0 = plant.initial_state() if x is None else np.asarray(x, dtype=np.float64)
    u = np.zeros(6)
    n = x0.size
    jac = np.empty((n, n))
    for i in range(n):
        dx = np.zeros(n)
        dx[i] = eps * max(1.0, abs(x0[i]))
        jac[:, i] = (plant.rhs(0.0, x0 + dx, u) - plant.rhs(0.0, x0 - dx, u)) / (2 * dx[i])
    return jac


STIFF_STEP: Final = 0.2
"""The largest :math:`h|\\lambda|` an RK4 substep ``h`` takes, :math:`\\lambda` the plant's fastest
eigenvalue at rest (:func:`stable_step_s`).  RK4 is stable up to :math:`h|\\lambda| = 2.8` on
the real axis; at 0.2 its local error is :math:`(h\\lambda)^5/120 < 3 \\cdot 10^{-6}` of the
state's change.  Every shipped config stays at :math:`h|\\lambda| \\le 0.11` with its own step
(5 ms; the links' and tanks' accuracy bounds, shorter), so none changes."""


MIN_STEP_S: Final = 2e-6
"""The shortest RK4 substep a plant may need [s].  A substep costs 2.5-6 microseconds of compiled
code, so below this a 20 s run takes minutes, a plant_node falls behind real time, and one tick
runs so long in machine code that no signal is seen until it ends (a long shallow tank in a hung
container, 10^-13 s).  Every parameter alone at either end of its range stays above it."""


def stable_step_s(plant: Plant, step_s: float) -> float:
    """The RK4 substep [s] for ``plant``: ``step_s``, or less where a fast loop needs it.

    A drive or attitude loop of time constant :math:`\\tau` is an eigenvalue :math:`-1/\\tau`, and
    a stiff rigging a high mode.  Either makes a fixed 5 ms step diverge or settle wrong below
    :math:`\\tau \\approx 2` ms.  The bound is :data:`STIFF_STEP` over the spectral radius of the
    Jacobian at rest.

    Raises
    ------
    ValueError
        If the substep would be shorter than :data:`MIN_STEP_S` (parameters far apart: masses,
        lengths or time constants).
    """
    radius = float(np.abs(np.linalg.eigvals(_jacobian(plant, None, 1e-6))).max())
    step = min(step_s, STIFF_STEP / radius) if radius > 0.0 else step_s
    if step < MIN_STEP_S:
        raise ValueError(f'these parameters give a mode of {radius:.3g}/s, which needs RK4 '
                         f'substeps of {step:.2g} s, below the {MIN_STEP_S:g} s this simulator '
                         'takes (a run would crawl): bring masses, lengths and time constants '
                         'closer together')
    return step


def loop_time_constant_s(plant: Plant, state: str, eps: float = 1e-6) -> float:
    """Time constant [s] of the slowest real (non-oscillating) mode that moves ``state`` (a tenth
    of its eigenvector or more), e.g. a vehicle's horizontal velocity loop (``'vx'``) as the
    load's coupling leaves it: what ``lead_time_s`` compensates (docs/theory.md 3.7).

    Raises
    ------
    ValueError
        If the plant has no such state or no real mode that moves it.
    """
    index = plant.state_labels.index(state)
    lam, vec = np.linalg.eig(_jacobian(plant, None, eps))
    rates = [-lam[k].real for k in range(lam.size)
             if abs(lam[k].imag) <= 1e-9 and lam[k].real < -1e-6
             and abs(vec[index, k]) >= 0.1 * np.linalg.norm(vec[:, k])]
    if not rates:
        raise ValueError(f'{plant.name}: no real mode moves {state}')
    return 1.0 / min(rates)


def modes(plant: Plant, x: FloatArray | None = None, eps: float = 1e-6) -> Modes:
    r"""The modes of the plant linearised about ``x`` (default: its initial state, at rest).

    Numerical Jacobian of ``rhs`` under zero command, from the same equations the simulation
    integrates; each complex pair :math:`\lambda` gives :math:`\omega = |\lambda|`,
    :math:`\zeta = -\mathrm{Re}\lambda/|\lambda|` (Huang 2023, section 1.4).  Repeated modes of
    symmetric planes are listed once; integrators (zero eigenvalues) and the constraint
    stabilisation of cables (:data:`~.kernels.BAUMGARTE_PER_S`, numerical, not physical) are
    left out.
    """
    lam = np.linalg.eigvals(_jacobian(plant, x, eps))
    osc = lam[(lam.imag > 1e-6) & (np.abs(lam.imag) > 1e-3 * np.abs(lam)) & (np.abs(lam) > 1e-3)]
    real = lam[(np.abs(lam.imag) <= 1e-3 * np.abs(lam)) & (np.abs(lam) > 1e-6)
               & (np.abs(lam + BAUMGARTE_PER_S) > 1e-3 * BAUMGARTE_PER_S)]
    pairs = sorted((abs(v) / (2 * math.pi), max(0.0, -v.real / abs(v)) if abs(v.real) > 1e-12
                    * abs(v) else 0.0) for v in osc)
    merged: list[tuple[float, float]] = []
    for f, z in pairs:  # symmetric planes (x and y) give the same mode twice
        if not merged or abs(f - merged[-1][0]) > 1e-6 * f:
            merged.append((float(f), float(z)))
    rates: list[float] = []
    for r in sorted(-float(v.real) for v in real):
        if not rates or abs(r - rates[-1]) > 1e-6 * abs(r):
            rates.append(r)
    return Modes(merged, rates)
