"""Plants by name, with flat parameter names (the CLI's --set, YAML files and plant_node)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Final

from vib_smoother_ros.plants.base import VelocityDrive
from vib_smoother_ros.plants.cranes import (
    BridgeCrane,
    LoadParams,
    QuadrotorParams,
    QuadrotorSlungLoad,
    TowerCrane,
)
from vib_smoother_ros.plants.link import FlexibleLink, LinkParams
from vib_smoother_ros.plants.payload import BeamParams, DistributedPayloadCrane

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

    from vib_smoother_ros.plants.base import Plant

PlantValue = float | bool | str

_DRIVE: Final = {'drive_time_constant_s': 0.05, 'drive_max_acceleration': 5.0}
_LOAD: Final = {'cable_length_m': 5.0, 'hook_mass_kg': 50.0, 'payload_mass_kg': 500.0,
                'damping_per_s': 0.0, 'wind_force_x_n': 0.0, 'wind_force_y_n': 0.0,
                'gust_force_n': 0.0, 'gust_period_s': 7.0, 'min_cable_m': 0.5, 'planar': False}


def _drive(p: Mapping[str, PlantValue]) -> VelocityDrive:
    return VelocityDrive(float(p['drive_time_constant_s']), float(p['drive_max_acceleration']))


def _load(p: Mapping[str, PlantValue], rigging: float) -> LoadParams:
    return LoadParams(
        cable_length_m=float(p['cable_length_m']), rigging_length_m=rigging,
        hook_mass_kg=float(p['hook_mass_kg']), payload_mass_kg=float(p['payload_mass_kg']),
        damping_per_s=float(p['damping_per_s']),
        wind_force_n=(float(p['wind_force_x_n']), float(p['wind_force_y_n'])),
        gust_force_n=float(p['gust_force_n']), gust_period_s=float(p['gust_period_s']),
        min_cable_m=float(p['min_cable_m']), planar=bool(p['planar']))


def _bridge(p: Mapping[str, PlantValue]) -> Plant:
    return BridgeCrane(_load(p, 0.0), _drive(p))


def _double(p: Mapping[str, PlantValue]) -> Plant:
    return BridgeCrane(_load(p, float(p['rigging_length_m'])), _drive(p))


def _tower(p: Mapping[str, PlantValue]) -> Plant:
    return TowerCrane(_load(p, 0.0), _drive(p), radius_m=float(p['radius_m']),
                      slew_drive=VelocityDrive(float(p['slew_time_constant_s']),
                                               float(p['slew_max_acceleration'])))


def _quad(p: Mapping[str, PlantValue]) -> Plant:
    return QuadrotorSlungLoad(QuadrotorParams(**{k: (bool(v) if k == 'planar' else float(v))
                                                 for k, v in p.items()}))


def _beam(p: Mapping[str, PlantValue]) -> Plant:
    return DistributedPayloadCrane(BeamParams(**{k: float(v) for k, v in p.items()
                                                 if k not in _DRIVE}), _drive(p))


def _link(p: Mapping[str, PlantValue]) -> Plant:
    kw = {k: float(v) for k, v in p.items() if k not in _DRIVE and k != 'link_model'}
    return FlexibleLink(LinkParams(model=str(p['link_model']), **kw), _drive(p))


PLANTS: Final[dict[str, tuple[dict[str, PlantValue], Callable[[Mapping[str, PlantValue]], Plant]]]] = {
    'bridge_crane': ({**_LOAD, **_DRIVE}, _bridge),
    'double_pendulum': ({**_LOAD, 'hook_mass_kg': 100.0, 'rigging_length_m': 1.5, **_DRIVE},
                        _double),
    'distributed_payload': ({'cable_length_m': 5.0, 'hook_mass_kg': 50.0,
                             'payload_mass_kg': 500.0, 'rigging_length_m': 2.0,
                             'beam_length_m': 3.0, **_DRIVE}, _beam),
    'tower_crane': ({**_LOAD, 'cable_length_m': 10.0, 'radius_m': 20.0,
                     'slew_time_constant_s': 0.1, 'slew_max_acceleration': 0.5, **_DRIVE},
                    _tower),
    'quadrotor_slung_load': ({'vehicle_mass_kg': 1.5, 'load_mass_kg': 0.3, 'cable_length_m': 1.0,
                              'attitude_time_constant_s': 0.1, 'velocity_time_constant_s': 1.0,
                              'max_tilt_rad': 0.5, 'max_thrust_n': 60.0, 'planar': False},
                             _quad),
    'flexible_link': ({'link_model': 'linear', 'frequency_hz': 5.0, 'damping_ratio': 0.01,
                       'participation_m': 0.05, 'epsilon': 0.0, 'frequency2_hz': 30.0,
                       'damping2_ratio': 0.01, 'participation2_m': 0.01,
                       'drive_time_constant_s': 0.02, 'drive_max_acceleration': 50.0}, _link),
}


def plant_defaults(name: str) -> dict[str, PlantValue]:
    """Default parameters of a plant.

    Raises
    ------
    ValueError
        For an unknown plant, listing the valid names.
    """
    if name not in PLANTS:
        raise ValueError(f'unknown plant {name!r}; valid: {", ".join(PLANTS)}')
    return dict(PLANTS[name][0])


def coerce(name: str, key: str, value: object) -> PlantValue:
    """Convert a parameter value (from YAML, --set or ROS) to the type of its default."""
    default = plant_defaults(name)[key]
    if isinstance(default, bool):
        if isinstance(value, str):
            if value.lower() not in ('true', 'false', '1', '0'):
                raise ValueError(f'{key} must be true or false, got {value!r}')
            return value.lower() in ('true', '1')
        return bool(value)
    if isinstance(default, str):
        return str(value)
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f'{key} must be a number, got {value!r}') from None


def make_plant(name: str, overrides: Mapping[str, object] | None = None) -> Plant:
    """Build a plant from its defaults and overrides (unknown names are an error listing valid)."""
    params = plant_defaults(name)
    unknown = sorted(set(overrides or {}) - set(params))
    if unknown:
        raise ValueError(f'unknown parameter(s) for {name}: {", ".join(unknown)}; valid: '
                         f'{", ".join(params)}')
    for k, v in (overrides or {}).items():
        params[k] = coerce(name, k, v)
    try:
        return PLANTS[name][1](params)
    except TypeError as err:
        raise ValueError(f'{name}: {err}') from None
