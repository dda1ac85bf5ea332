"""Plants by name: one entry each, a parameter dataclass and the class that simulates it.

Adding a plant is one :class:`PlantDef` in :data:`PLANTS` plus its module: the parameter names,
defaults, ranges and descriptions come from the dataclass's :func:`~vib_smoother_ros.params.param`
fields, and the command line, plant_node, config files and the test parametrisation read them
from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

from vib_smoother_ros.params import ParamError, Value, build, defaults, specs_of
from vib_smoother_ros.plants.aerial import (
    HelicopterParams,
    QuadrotorContainer,
    QuadrotorContainerParams,
    QuadrotorParams,
    QuadrotorSlungLoad,
)
from vib_smoother_ros.plants.base import stable_step_s
from vib_smoother_ros.plants.cranes import (
    BridgeCrane,
    DoublePendulumParams,
    LoadParams,
    TowerCrane,
    TowerCraneParams,
)
from vib_smoother_ros.plants.dual import DualCrane, DualCraneParams
from vib_smoother_ros.plants.link import FlexibleLink, LinkParams
from vib_smoother_ros.plants.payload import BeamParams, DistributedPayloadCrane
from vib_smoother_ros.plants.simulate import DEFAULT_STEP_S
from vib_smoother_ros.plants.sloshing import (
    LinkSloshing,
    LinkSloshingParams,
    PendulumSloshing,
    PendulumSloshingParams,
    SloshingTank,
    SloshingTankParams,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

    from vib_smoother_ros.params import ParamSpec
    from vib_smoother_ros.plants.base import Plant


@dataclass(frozen=True, slots=True)
class PlantDef:
    """One entry of :data:`PLANTS`.

    ``axes`` are the Twist axes the plant moves on; ``evidence`` is the axis and full speed
    [m/s or rad/s] of the closed-loop evidence move, and ``cases`` the parameter sets it is
    checked at (tests and benchmarks read them; one per distinct configuration worth showing).
    """

    name: str
    params: type
    make: Callable[[Any], Plant]
    description: str
    axes: tuple[str, ...]
    evidence: tuple[tuple[int, float, dict[str, Value]], ...] = ()

    def specs(self) -> tuple[ParamSpec, ...]:
        """The plant's parameter table."""
        return specs_of(self.params)


PLANTS: Final[tuple[PlantDef, ...]] = (
    PlantDef('bridge_crane', LoadParams, BridgeCrane,
             'trolley and bridge carry the suspension point, hoist; a single pendulum in 3-D',
             ('linear.x', 'linear.y', 'linear.z'),
             ((0, 1.0, {'cable_length_m': 8.0}),)),
    PlantDef('double_pendulum', DoublePendulumParams, BridgeCrane,
             'bridge crane with the payload on rigging below the hook', ('linear.x', 'linear.y',
                                                                         'linear.z'),
             ((0, 1.0, {'cable_length_m': 6.0, 'rigging_length_m': 2.0}),)),
    PlantDef('distributed_payload', BeamParams, DistributedPayloadCrane,
             'a slender beam slung from the hook by two cables (planar)', ('linear.x',),
             ((0, 1.0, {}),)),
    PlantDef('tower_crane', TowerCraneParams, TowerCrane,
             'slew and trolley radius carry the suspension point, hoist',
             ('linear.x', 'linear.z', 'angular.z'),
             ((5, 0.1, {'cable_length_m': 12.0}), (0, 1.0, {'cable_length_m': 12.0}))),
    PlantDef('dual_crane', DualCraneParams, DualCrane,
             'two trolleys carry a rigid bar on two cables, one command for both; 3-D or planar',
             ('linear.x', 'linear.y', 'linear.z'),
             ((0, 1.0, {}), (1, 1.0, {'trolley_span_m': 6.0, 'min_cable_m': 1.5}))),
    PlantDef('quadrotor_slung_load', QuadrotorParams, QuadrotorSlungLoad,
             'a quadrotor tracking velocity through its attitude loop, load on a cable',
             ('linear.x', 'linear.y', 'linear.z'), ((0, 1.0, {}),)),
    PlantDef('helicopter_slung_load', HelicopterParams, QuadrotorSlungLoad,
             'a helicopter near hover with a slung load: the quadrotor model, its own numbers',
             ('linear.x', 'linear.y', 'linear.z'), ((0, 3.0, {}),)),
    PlantDef('quadrotor_slung_container', QuadrotorContainerParams, QuadrotorContainer,
             'a quadrotor carrying a liquid container on a cable: swing and sloshing (planar)',
             ('linear.x', 'linear.z'), ((0, 1.0, {}),)),
    PlantDef('flexible_link', LinkParams, FlexibleLink,
             'rotating joint and the bending mode(s) of a flexible link', ('angular.z',),
             ((5, 1.0, {'frequency_hz': 5.0}),)),
    PlantDef('sloshing_tank', SloshingTankParams, SloshingTank,
             'a liquid tank on trolley and bridge drives: linear or amplitude-dependent sloshing, '
             'rectangular (2-D, 3-D) or cylindrical', ('linear.x', 'linear.y'),
             ((0, 0.2, {}),)),
    PlantDef('pendulum_sloshing', PendulumSloshingParams, PendulumSloshing,
             'a liquid container on a crane cable: cable swing coupled with sloshing (planar)',
             ('linear.x',), ((0, 0.5, {}),)),
    PlantDef('link_sloshing', LinkSloshingParams, LinkSloshing,
             'a liquid container at the tip of a flexible link', ('angular.z',),
             ((5, 0.2, {}),)),
)
PLANT_BY_NAME: Final = {p.name: p for p in PLANTS}
PLANT_NAMES: Final = tuple(PLANT_BY_NAME)


def plant_def(name: str) -> PlantDef:
    """The registry entry of a plant.

    Raises
    ------
    ParamError
        For an unknown plant, listing the valid names.
    """
    try:
        return PLANT_BY_NAME[name]
    except KeyError:
        raise ParamError(f'unknown plant {name!r}; valid: {", ".join(PLANT_NAMES)}') from None


def plant_defaults(name: str) -> dict[str, Value]:
    """Default parameters of a plant (ValueError for an unknown one)."""
    return defaults(plant_def(name).params)


def make_plant(name: str, overrides: Mapping[str, object] | None = None) -> Plant:
    """Build a plant from its defaults and overrides (unknown names are an error listing the
    valid ones; values follow :func:`vib_smoother_ros.params.build`'s rules), with its RK4
    substep bounded by its fastest loop (:func:`~.base.stable_step_s`)."""
    entry = plant_def(name)
    try:
        plant = entry.make(build(entry.params, dict(overrides or {}), what=name))
        plant.name = name  # one class may serve several entries (bridge crane, double pendulum)
        plant.max_step_s = stable_step_s(plant, getattr(plant, 'max_step_s', DEFAULT_STEP_S))
    except ParamError:
        raise
    except (TypeError, ValueError) as err:
        raise ParamError(f'{name}: {err}') from None
    return plant
