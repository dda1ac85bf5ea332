"""plant_node: a simulated crane, slung load or flexible link in place of the hardware.

A lifecycle node (``autostart`` by default) that steps the chosen plant (parameter ``model``) at
``rate_hz`` driven by ``cmd_vel_smoothed`` (remappable; TwistStamped with ``use_stamped``)
and publishes what :func:`vib_smoother_ros.messages.plant_messages` builds:
``joint_states`` (joint positions in ``position``, their rates in ``velocity``), ``cable_length``
(sensor-data QoS, as an encoder) and ``payload_pose``; with ``publish_clock``, ``/clock`` with
the simulated time.  With ``real_time`` (default) each step integrates the wall time elapsed
since the last one, so a late timer under load delays the samples but never slows the physics;
the late ticks are counted and reported in its diagnostics.  Like a real drive, the plant stops
(through its own deceleration) when no command has come for ``command_timeout_s``.

Each command acts from the moment its callback ran, as a drive acts on a setpoint when it gets
it: the step is split at the arrivals (:func:`~vib_smoother_ros.plants.simulate.step_through`).
Holding the latest command over the whole step instead delayed each one by 0-1 period as the
smoother's timer and the plant's fell against each other, a jitter of the simulator's own making
(it left 0.1-0.8 % of an unshaped move's swing after a shaped one on a quiet machine, against
0.05 % with exact timing).  The middleware's own receipt time would be better still, but it
comes in the message info, which Jazzy's EventsExecutor cannot deliver, and the
SingleThreadedExecutor that can costs this node twice the CPU.  Without ``real_time`` the latest
command is held over each step of one period.

On arrival, the timing of both processes reaches the physics: a smoother tick 20-45 ms late on a
loaded VM drops or delays the commands it should have sent, and one such command shifted is
enough to leave swing (0.05-2.6 % of an unshaped move's, measured on 2026-12-21 against 0.05 %
with exact timing).  With ``playout_delay_s`` (stamped commands) the plant is a drive with a
setpoint buffer instead: each command acts at its stamp plus that delay, as commands stamped on
the smoother's tick grid (:func:`vib_smoother_ros.messages.tick_messages`) are meant to, and only
one that arrives later than that acts late, on arrival (``late_commands`` in diagnostics).  A stamp
more than the delay ahead of its arrival (clocks apart, or a smoother that has run many ticks
ahead) acts twice the delay after arrival, never later.  Waiting commands act in time order; the
command timeout runs from when the last one acts; a clock that goes back makes what waits act at
once.  The e-stop's zero is a stamped command too: it acts the delay after the smoother sent it.

Plant parameters are declared from the plant registry, read-only (another plant is a restart).
A model that diverges (:class:`~vib_smoother_ros.plants.simulate.DivergenceError`) stops: one ERROR
line, no further messages but diagnostics at ERROR, never a non-finite reading.
"""

from __future__ import annotations

import bisect
import dataclasses
import sys
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from vib_smoother_ros import codec, messages
from vib_smoother_ros.engine.diagnostics import ERROR, OK, WARN, Entry
from vib_smoother_ros.nodes.common import (
    COMMAND_QOS,
    SENSOR_QOS,
    load_node_parameters,
    spin,
    start,
)
from vib_smoother_ros.params import ParamError, build
from vib_smoother_ros.params_file import ros_args
from vib_smoother_ros.plants.registry import make_plant, plant_def
from vib_smoother_ros.plants.settings import (
    PLANT_NODE_NAMES,
    PLANT_NODE_SPECS,
    PlantNodeSettings,
    plant_from_files,
)
from vib_smoother_ros.plants.simulate import DivergenceError, step_through
from vib_smoother_ros.types import NS_PER_S

if TYPE_CHECKING:
    from rclpy.parameter import Parameter

    from vib_smoother_ros.types import FloatArray

MAX_STEP_PERIODS: Final = 10  # a longer gap integrates at most this many periods (a stall)


class PlantNode(LifecycleNode):
    """A plant from the registry, stepped on a timer (module docstring)."""

    def __init__(self, argv: list[str] | None = None, **node_kwargs: Any) -> None:
        super().__init__('plant', allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=False, **node_kwargs)
        args = list(sys.argv if argv is None else argv)
        files, overrides = ros_args(args)
        model = plant_from_files(files, node=self.get_name(), namespace=self.get_namespace(),
                                 overrides=overrides)[0].model  # the model names the specs
        plant_specs = [dataclasses.replace(s, read_only=True) for s in plant_def(model).specs()]
        values = load_node_parameters(self, (*PLANT_NODE_SPECS, *plant_specs), args)
        self._settings = build(PlantNodeSettings, {k: v for k, v in values.items()
                                                   if k in PLANT_NODE_NAMES}, what='plant')
        self._plant = make_plant(model, {s.name: values[s.name] for s in plant_specs})
        self._fqn = f'{self.get_namespace().rstrip("/")}/{self.get_name()}'
        self._stamped = self._settings.use_stamped
        self._x = self._plant.initial_state()
        self._cmd = np.zeros(6)
        self._arrived: list[tuple[int, FloatArray]] = []  # (acts at [ns], command), not yet used
        self._playout_ns = round(self._settings.playout_delay_s * NS_PER_S)
        self._commands = self._late_commands = 0
        self._t = 0.0
        self._last_cmd_ns: int | None = None
        self._last_tick_ns: int | None = None
        self._ticks = self._late = 0
        self._diverged = ''  # why the model stopped (DivergenceError), '' while it runs
        self._entities: list[Any] = []
        self._timer = self._diag_timer = None
        if self._settings.publish_clock and self.get_parameter('use_sim_time').value:
            raise ParamError('publish_clock with use_sim_time: the plant would tick on the /clock '
                             'it publishes itself (it is the clock: leave use_sim_time false)')
        self.add_on_set_parameters_callback(self._refuse_changes)
        if self._settings.autostart:
            self.trigger_configure()
            self.trigger_activate()

    @staticmethod
    def _refuse_changes(params: list[Parameter]) -> SetParametersResult:
        """Every parameter is set at start: the declared ones are read-only (rclpy refuses them
        before this), ``use_sim_time`` (the tick clock) and undeclared names are refused here."""
        names = ', '.join(p.name for p in params)
        return SetParametersResult(successful=False, reason=f'{names}: plant_node parameters are '
                                   'set at start; restart the node with the new values')

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Publishers and the command subscription."""
        self._pubs = {messages.JOINT_STATES: self.create_publisher(JointState,
                                                                    messages.JOINT_STATES, 10),
                      messages.CABLE_LENGTH: self.create_publisher(Float64, messages.CABLE_LENGTH,
                                                                    SENSOR_QOS),
                      messages.PAYLOAD_POSE: self.create_publisher(PoseStamped,
                                                                    messages.PAYLOAD_POSE, 10)}
        self._diag = self.create_publisher(DiagnosticArray, messages.DIAGNOSTICS, 10)
        self._clock_pub = (self.create_publisher(Clock, messages.CLOCK_TOPIC, 10)
                       if self._settings.publish_clock else None)
        self._entities = [*self._pubs.values(), self._diag,
                          self.create_subscription(TwistStamped if self._stamped else Twist,
                                                   messages.OUTPUT, self._on_command,
                                                   COMMAND_QOS, raw=True)]
        if self._clock_pub is not None:
            self._entities.append(self._clock_pub)
        self.get_logger().info(f'simulating {self._plant.name} at {self._settings.rate_hz:g} Hz')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start stepping and publishing (refused once the model has diverged)."""
        if self._diverged:
            self.get_logger().error(f'cannot activate: {self._diverged}; restart the node')
            return TransitionCallbackReturn.FAILURE
        self._last_tick_ns = None
        self._timer = self.create_timer(1.0 / self._settings.rate_hz, self._on_tick)
        self._diag_timer = self.create_timer(1.0, self._on_diagnostics)
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop stepping (the simulated plant freezes)."""
        self._stop_timers()
        return super().on_deactivate(state)

    def _stop_timers(self) -> None:
        for timer in (self._timer, self._diag_timer):
            if timer is not None:
                self.destroy_timer(timer)
        self._timer = self._diag_timer = None

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release publishers, subscriptions and, on a shutdown from active, the timers."""
        self._stop_timers()
        for e in self._entities:
            if hasattr(e, 'publish'):
                self.destroy_publisher(e)
            else:
                self.destroy_subscription(e)
        self._entities = []
        return TransitionCallbackReturn.SUCCESS

    on_shutdown = on_cleanup

    def _on_command(self, data: bytes) -> None:
        try:
            vec, _, stamp = messages.decode_command(data, stamped=self._stamped)
        except codec.DecodeError:
            return
        if all(np.isfinite(vec)):
            now = self.get_clock().now().nanoseconds
            acts = now
            if self._playout_ns and stamp is not None:  # module docstring
                acts = min(max(now, stamp + self._playout_ns), now + 2 * self._playout_ns)
                self._commands += 1
                self._late_commands += now > stamp + self._playout_ns
            self._last_cmd_ns = acts  # the timeout runs from the last command's time to act
            if self._timer is None:  # inactive: not stepping, only the latest counts
                self._arrived.clear()
            bisect.insort(self._arrived, (acts, np.asarray(vec)), key=lambda e: e[0])

    def _on_tick(self) -> None:
        period = 1.0 / self._settings.rate_hz
        now = self.get_clock().now().nanoseconds
        if self._last_tick_ns is None or not self._settings.real_time:
            dt = period
        else:
            dt = min(max((now - self._last_tick_ns) / NS_PER_S, 0.0), MAX_STEP_PERIODS * period)
        if self._last_tick_ns is not None and dt > 1.5 * period:
            self._late += 1
        if self._last_tick_ns is not None and now < self._last_tick_ns:  # the clock went back:
            self._arrived = [(now, c) for _, c in self._arrived]  # what waits acts at once,
            self._last_cmd_ns = now  # and the timeout starts again
        self._last_tick_ns = now
        self._ticks += 1
        timeout = self._settings.command_timeout_s * NS_PER_S
        if self._last_cmd_ns is not None and now - self._last_cmd_ns > timeout:
            self._cmd = np.zeros(6)  # the smoother went silent: a real drive would stop
        start = now - round(dt * NS_PER_S)  # each command from when it acts (module docstring)
        due = bisect.bisect_right(self._arrived, now, key=lambda e: e[0])  # kept in time order
        arrivals = [((a - start) / NS_PER_S if self._settings.real_time else 0.0, c)
                    for a, c in self._arrived[:due]]
        del self._arrived[:due]  # the rest is played out later
        try:
            self._x, self._cmd = step_through(self._plant, self._t, self._x, self._cmd, dt,
                                              arrivals)
        except DivergenceError as err:  # publish nothing more: a non-finite state is no reading
            self._diverged = str(err)
            self.get_logger().error(f'{err}; the simulation stops (restart the node)')
            self.destroy_timer(self._timer)
            self._timer = None
            return
        self._t += dt
        for topic, _, _, data in messages.plant_messages(self._plant, self._x, self._cmd, now):
            self._pubs[topic].publish(data)
        if self._clock_pub is not None:
            self._clock_pub.publish(codec.clock(round(self._t * NS_PER_S)))

    def _on_diagnostics(self) -> None:
        late = self._late / self._ticks if self._ticks else 0.0
        late_commands = self._late_commands / self._commands if self._commands else 0.0
        level = ERROR if self._diverged else WARN if max(late, late_commands) > 0.01 else OK
        message = (self._diverged if self._diverged else
                   'late ticks: the physics integrated the real elapsed time' if late > 0.01 else
                   'late commands: acted on arrival, after their playout time'
                   if late_commands > 0.01 else 'stepping')
        values = {'ticks': str(self._ticks), 'late_ticks': str(self._late),
                  'simulated_s': f'{self._t:.3f}',
                  'real_time': 'true' if self._settings.real_time else 'false'}
        if self._playout_ns:
            values |= {'commands': str(self._commands), 'late_commands': str(self._late_commands)}
        entry = Entry(level, f'{self._fqn}: simulation', message, values, self._plant.name)
        now = self.get_clock().now().nanoseconds
        self._diag.publish(codec.diagnostic_array(now, [entry]))


def main(argv: list[str] | None = None) -> int:
    """Console script ``plant_node``."""
    args = sys.argv if argv is None else argv
    node = start('plant_node', PlantNode, args)
    if isinstance(node, int):
        return node
    return spin(node)


if __name__ == '__main__':
    sys.exit(main())
