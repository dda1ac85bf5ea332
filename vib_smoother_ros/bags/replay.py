"""Offline replay: a bag through the one driver, as smoother_node would run it, without DDS.

The bag's inputs on smoother_node's topics (``/cmd_vel``, ``/cable_length``, ``/cable_length_2``,
``/estop``, ``/joint_states`` for position feedback and the swing input, ``/move_by``,
``/move_to``) are streamed into :class:`~vib_smoother_ros.engine.driver.Driver`, which ticks at
``rate_hz`` from the bag's first message; the output bag holds the inputs and the node's outputs
(:mod:`vib_smoother_ros.messages`).  With a plant, the plant's cable length, positions and swing
feed the smoother as plant_node's would live (the bag's ``/joint_states`` are then not inputs),
the plant starts at the bag's first valid cable length, and its messages are written too.
Nothing reads a clock: two runs write byte-identical message data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from typing import TYPE_CHECKING

from vib_smoother_ros import codec, messages
from vib_smoother_ros.bags.io import (
    BagError,
    bag_span,
    bag_topics,
    iter_messages,
    open_writer,
    within_gap,
)
from vib_smoother_ros.engine.driver import Driver, offline_end_ns, run_offline
from vib_smoother_ros.engine.settings import smoother_from_files
from vib_smoother_ros.plants.registry import make_plant, plant_def
from vib_smoother_ros.plants.settings import plant_from_files
from vib_smoother_ros.types import MAX_GAP_S, NS_PER_S

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Sequence
    from pathlib import Path

    from vib_smoother_ros.bags.io import BagWriter, RawMessage
    from vib_smoother_ros.engine.driver import Tick
    from vib_smoother_ros.plants.base import Plant


@dataclass(frozen=True, slots=True)
class ReplaySummary:
    """What a replay did."""

    ticks: int
    inputs: int
    written: int
    duration_s: float
    refused_commands: int
    refused_lengths: int
    warnings: tuple[str, ...]


def _first_length(bag: str | Path, lo: float, hi: float) -> float | None:
    """The bag's first plausible cable length [m], or None (reads only up to it)."""
    for m in iter_messages(bag, ['/cable_length']):
        try:
            x = codec.read_float64(m.data)
        except codec.DecodeError as err:
            raise BagError(f'{bag}: /cable_length at {m.stamp_ns} ns: {err}') from None
        if math.isfinite(x) and lo <= x <= hi:
            return x
    return None




def replay(in_bag: str | Path, params: str | Path | Sequence[str | Path], out_bag: str | Path, *,
           plant_model: str | None = None, overwrite: bool = False,
           max_gap_s: float = MAX_GAP_S, progress: Callable[[float], None] | None = None,
           overrides: dict[str, object] | None = None) -> ReplaySummary:
    """Replay ``in_bag`` through the smoother (and plant) configured by ``params`` (a params
    file, or several read in order, later ones winning).

    ``overrides`` replace smoother parameters (the sweep's grid values).

    Raises
    ------
    BagError
        Unreadable or damaged bag, no ``/cmd_vel``, a wrong message type, a wild gap, or an output
        that may not be written.
    ParamsFileError, ConfigError
        For unusable parameters.
    """
    topics = bag_topics(in_bag)
    files = [params] if isinstance(params, str | PathLike) else list(params)
    config, settings, warnings = smoother_from_files(files, overrides=overrides)
    want = messages.command_type(settings.use_stamped)
    if '/cmd_vel' not in topics:
        raise BagError(f'{in_bag}: no /cmd_vel messages to replay')
    if topics['/cmd_vel'] != want:
        raise BagError(f'{in_bag}: /cmd_vel has type {topics["/cmd_vel"]}, but the params say '
                       f'{want} (use_stamped: {str(settings.use_stamped).lower()})')
    plant: Plant | None = None
    if plant_model is not None:
        _, plant_values, more = plant_from_files(files, model=plant_model)
        warnings = [*warnings, *more]
        first = _first_length(in_bag, config.min_length_m, config.max_length_m) if (
            '/cable_length' in topics) else None
        if first is not None and 'cable_length_m' in {s.name for s in
                                                      plant_def(plant_model).specs()}:
            plant_values['cable_length_m'] = first
        plant = make_plant(plant_model, plant_values)
    start, end, count = bag_span(in_bag)
    if count == 0:  # e.g. what a recorder writes when nothing was published: no span to replay
        raise BagError(f'{in_bag}: no /cmd_vel messages to replay (the bag holds no messages)')
    driver = Driver(config, name='/smoother', plant=plant, feedback=settings.feedback(),
                    hardware_id=settings.hardware_id)
    end = offline_end_ns(end, config)
    shaped = config.shaped
    stamped = settings.use_stamped
    counts = {'inputs': 0}

    with open_writer(out_bag, overwrite=overwrite, inputs=[in_bag, *files]) as w:
        w.set_metadata('vib_smoother.replay_of', str(in_bag))

        def on_input(stamp: int, kind: str, payload: object) -> None:
            counts['inputs'] += 1

        def on_tick(tick: Tick) -> None:
            for topic, kind, stamp, data in messages.tick_messages(tick, stamped=stamped,
                                                                   shaped=shaped):
                w.write('/' + topic.lstrip('/'), kind, stamp, data)
            if tick.plant is not None and plant is not None:
                for topic, kind, stamp, data in messages.plant_messages(
                        plant, tick.plant.x, tick.command, tick.plant.stamp_ns):
                    name = (messages.PLANT_CABLE_LENGTH if topic == messages.CABLE_LENGTH
                            else f'/{topic}')
                    w.write(name, kind, stamp, data)

        copied = {f'/{t}' for t in messages.INPUTS} - ({'/joint_states'} if plant else set())
        last = [start]
        raw = _copying(w, within_gap(in_bag, iter_messages(in_bag), max_gap_s, last), copied)
        events = messages.input_events(raw, stamped=stamped, feedback=settings.feedback(),
                                       swing_joint=settings.swing_joint
                                       if config.tuning == 'measured' else None,
                                       measurements=plant is None)
        def real_end() -> int:  # rosbag2's end is its last stamp plus 1 ns
            return min(end, offline_end_ns(last[0] + 1, config))

        try:
            ticks = run_offline(driver, events, start_ns=start, end_ns=end, on_tick=on_tick,
                                on_input=on_input, progress=progress, until=real_end)
        except codec.DecodeError as err:
            raise BagError(f'{in_bag}: {err}') from None
        written = w.count
    status = driver.engine.status()
    return ReplaySummary(ticks, counts['inputs'], written, (real_end() - start) / NS_PER_S,
                         status.refused_commands, status.refused_lengths, tuple(warnings))


def _copying(w: BagWriter, msgs: Iterator[RawMessage], topics: set[str]
             ) -> Iterator[RawMessage]:
    """The messages, those on ``topics`` (the inputs) also written to the output as read."""
    for m in msgs:
        if m.topic in topics:
            w.write(m.topic, m.msgtype, m.stamp_ns, m.data)
        yield m

