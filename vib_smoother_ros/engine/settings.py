"""smoother_node's own settings: how its topics map onto the driver (ROS-free, so offline replay
honours them exactly as the node does).  All read-only: changing them is a restart."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

from vib_smoother_ros import params_file
from vib_smoother_ros.engine.config import SPECS as ENGINE_SPECS
from vib_smoother_ros.engine.config import ConfigError, SmootherConfig, entries_of
from vib_smoother_ros.params import ParamError, build, check, param, specs_of
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from pathlib import Path


@dataclass(frozen=True, slots=True)
class NodeSettings:
    """The node's settings (module docstring)."""

    use_stamped: bool = param(False, 'TwistStamped in and out instead of Twist', read_only=True)
    hardware_id: str = param('vib_smoother', 'hardware_id of the diagnostic statuses (the crane '
                             'or drive this node serves)', read_only=True)
    autostart: bool = param(True, 'configure and activate at start-up, without a lifecycle '
                            'manager', read_only=True)
    position_joints: str = param('', 'position feedback: AXIS=JOINT of the position '
                                 'JointState, e.g. "linear.x=trolley,angular.z=slew"; "" for none',
                                 read_only=True)
    swing_joint: str = param('swing_x', 'joint of the swing JointState that tuning measured '
                             'tracks', read_only=True)
    locked_parameters: tuple[str, ...] = param(
        (), 'parameters that refuse changes at run time, e.g. ["max_velocity", '
        '"max_acceleration", "mode", "shaper"] (a site lock); shaper also locks axis_shapers, '
        'tuning axis_tuning, and mode axes', read_only=True)

    def __post_init__(self) -> None:
        try:
            check(self)
        except ParamError as err:
            raise ConfigError(str(err)) from None
        self.feedback()
        engine = {s.name for s in ENGINE_SPECS}
        bad = sorted(set(self.locked_parameters) - engine)
        if bad:
            raise ConfigError(f'locked_parameters names unknown parameter(s) {", ".join(bad)}')

    def lock_on(self, name: str) -> str | None:
        """The locked parameter that refuses a change of ``name``: itself, or one that
        ``LOCK_COVERS`` says it stands behind; None when it may change."""
        return next((lock for lock in self.locked_parameters
                     if name == lock or name in LOCK_COVERS.get(lock, ())), None)

    def feedback(self) -> dict[int, str]:
        """Position feedback: joint name per axis index."""
        return {AXES.index(axis): joint for axis, joint in entries_of(self.position_joints,
                                                                     'position_joints')}


LOCK_COVERS: Final = {'shaper': ('axis_shapers',), 'tuning': ('axis_tuning',), 'mode': ('axes',)}
"""A lock on a parameter also locks those that override it per axis or take axes out of it: with
``shaper`` and ``mode`` locked, ``axis_shapers: "linear.x=none"`` and ``axes: []`` turned shaping
off at speed (a live review, 2026-12-22)."""

NODE_SPECS: Final = specs_of(NodeSettings)
NODE_NAMES: Final = frozenset(s.name for s in NODE_SPECS)


def smoother_from_files(files: Sequence[str | Path], *, node: str = 'smoother',
                        namespace: str = '/', overrides: Mapping[str, object] | None = None
                        ) -> tuple[SmootherConfig, NodeSettings, list[str]]:
    """The smoother's configuration, node settings and loader warnings from params files.

    One loader for smoother_node and every command (:mod:`vib_smoother_ros.params_file`).

    Raises
    ------
    ParamsFileError
        For a malformed file or an unknown name in the node's own section.
    ConfigError
        For an invalid configuration.
    """
    loaded = params_file.load(files, (*ENGINE_SPECS, *NODE_SPECS), node=node,
                              namespace=namespace, overrides=overrides)
    engine = {k: v for k, v in loaded.values.items() if k not in NODE_NAMES
              and k not in params_file.ROS_RESERVED}
    node_values = {k: v for k, v in loaded.values.items() if k in NODE_NAMES}
    try:
        settings = build(NodeSettings, node_values, what=node)
    except ParamError as err:
        raise ConfigError(str(err)) from None
    return SmootherConfig.from_mapping(engine), settings, loaded.warnings
