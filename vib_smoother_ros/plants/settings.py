"""plant_node's own settings, and the plant a params file describes (ROS-free, one loader)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

from vib_smoother_ros import params_file
from vib_smoother_ros.params import ParamError, Value, build, check, defaults, param, specs_of
from vib_smoother_ros.plants.registry import PLANT_NAMES, plant_def

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from pathlib import Path


@dataclass(frozen=True, slots=True)
class PlantNodeSettings:
    """How plant_node runs its plant."""

    model: str = param('bridge_crane', 'the plant to simulate', choices=PLANT_NAMES,
                       read_only=True)
    rate_hz: float = param(100.0, 'simulation step and publish rate [Hz]', lo=1.0, hi=2000.0,
                           read_only=True)
    publish_clock: bool = param(False, 'publish /clock with the simulated time', read_only=True)
    use_stamped: bool = param(False, 'TwistStamped commands instead of Twist', read_only=True)
    command_timeout_s: float = param(1.0, 'no command for this long: the drives are commanded '
                                     'to stop (their own deceleration applies) [s]', lo=0.01,
                                     hi=60.0, read_only=True)
    autostart: bool = param(True, 'configure and activate at start-up, without a lifecycle '
                            'manager', read_only=True)
    real_time: bool = param(True, 'integrate the real time elapsed between ticks (a late tick '
                            'integrates longer), so the simulation keeps wall time under load',
                            read_only=True)
    playout_delay_s: float = param(0.0, 'with use_stamped and real_time: each command acts at '
                                   'its header stamp plus this delay, on arrival if it comes '
                                   'later, and never more than twice this after arrival (choose '
                                   'it above the sender\'s period; a drive with a setpoint '
                                   'buffer: the scheduling jitter of the sender and the '
                                   'middleware no longer reaches the physics); 0: on arrival [s]',
                                   lo=0.0, hi=1.0, read_only=True)

    def __post_init__(self) -> None:
        check(self)
        if self.playout_delay_s > 0.0 and not (self.use_stamped and self.real_time):
            raise ParamError('playout_delay_s needs use_stamped and real_time: it plays each '
                             'command at its stamp, in wall time')


PLANT_NODE_SPECS: Final = specs_of(PlantNodeSettings)
PLANT_NODE_NAMES: Final = frozenset(s.name for s in PLANT_NODE_SPECS)


def plant_from_files(files: Sequence[str | Path], *, node: str = 'plant', namespace: str = '/',
                     overrides: Mapping[str, object] | None = None, model: str | None = None
                     ) -> tuple[PlantNodeSettings, dict[str, Value], list[str]]:
    """plant_node's settings, the plant's parameters and the loader's warnings.

    ``model`` (the command line's ``--plant``) overrides the file's; the file's plant
    parameters are then used only if the file describes the same model (else a warning).

    Raises
    ------
    ParamsFileError
        For a malformed file, an unknown name or an invalid value.
    """
    every = {s.name for d in map(plant_def, PLANT_NAMES) for s in d.specs()}
    loose = params_file.load(files, PLANT_NODE_SPECS, node=node, namespace=namespace,
                             overrides=overrides, extra_known=every)
    file_model = str(loose.values.get('model', defaults(PlantNodeSettings)['model']))
    chosen = model or file_model
    entry = plant_def(chosen)
    loaded = params_file.load(files, (*PLANT_NODE_SPECS, *entry.specs()), node=node,
                              namespace=namespace, overrides=overrides,
                              extra_known=every if chosen != file_model else ())
    warnings = list(loaded.warnings)
    plant_values = {k: v for k, v in loaded.values.items() if k not in PLANT_NODE_NAMES
                    and k not in params_file.ROS_RESERVED}
    if chosen != file_model:
        if plant_values:
            warnings.append(f'the params describe {file_model}, not {chosen}: its plant '
                            'parameters are not used')
        plant_values = {}
    node_values = {k: v for k, v in loaded.values.items() if k in PLANT_NODE_NAMES}
    node_values['model'] = chosen
    try:
        settings = build(PlantNodeSettings, node_values, what=node)
    except ParamError as err:
        raise params_file.ParamsFileError(str(err)) from None
    return settings, plant_values, warnings
