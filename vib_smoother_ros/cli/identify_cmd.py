"""``vib-smoother identify``: the swing's frequency law, damping and rigging offset from bags,
and a ``smoother:`` params section the node loads as is."""

from __future__ import annotations

from contextlib import ExitStack
from datetime import UTC, datetime
from typing import TYPE_CHECKING

import yaml

from vib_smoother_ros.bags.io import check_output, staged
from vib_smoother_ros.cli.common import (
    CliError,
    add_max_gap_argument,
    add_output_arguments,
    distinct_bags,
    distinct_outputs,
    json_text,
    max_gap_s,
    plot_file,
    progress_bar,
    write_plot,
)
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    import argparse

    from vib_smoother_ros.bags.identify import Identification


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('identify', help='identify the swing (frequency law, damping, rigging '
                       'offset) from recorded bags and write the tuning')
    p.add_argument('bags', nargs='+', metavar='BAG', help='recorded bags (rosbag2, MCAP)')
    p.add_argument('--swing-topic', default='/joint_states', metavar='TOPIC[:JOINT]',
                   help='swing: sensor_msgs/JointState (joint, default swing_x for linear.x), '
                   'std_msgs/Float64 [rad] or sensor_msgs/Imu (default /joint_states)')
    p.add_argument('--length-topic', metavar='TOPIC',
                   help='cable length, std_msgs/Float64 [m] (default: a replay\'s '
                   '/plant/cable_length, else /cable_length, if the bag has it)')
    p.add_argument('--command-topic', metavar='TOPIC',
                   help='drive command, Twist (default /cmd_vel_smoothed, else /cmd_vel)')
    p.add_argument('--axis', default='linear.x', choices=AXES,
                   help='the moving axis (default linear.x)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--output', metavar='PARAMS.yaml', help='write the smoother: params section')
    p.add_argument('--plot', metavar='FILE.png', help='segment fits and the frequency law')
    add_max_gap_argument(p, 'messages')
    add_output_arguments(p)
    p.set_defaults(func=run_identify)


def run_identify(args: argparse.Namespace) -> None:
    """Identify, print, and write what was asked."""
    from vib_smoother_ros.bags.identify import identify
    from vib_smoother_ros.plots import plot_identification

    topic, _, joint = args.swing_topic.partition(':')
    if not topic.startswith('/'):
        raise CliError(f'--swing-topic must be an absolute topic, got {args.swing_topic!r}')
    distinct_bags(args.bags)
    gap = max_gap_s(args)
    distinct_outputs(output=args.output, plot=args.plot)
    plot_file(args.plot, overwrite=args.overwrite, inputs=args.bags)
    if args.output:  # checked before the work, written after it
        check_output(args.output, overwrite=args.overwrite, inputs=args.bags, kind='file')
    outputs = [o for o in (args.output, args.plot) if o]
    with progress_bar(args, 'identify') as bar:
        ident = identify(args.bags, swing_topic=topic, swing_joint=joint or None,
                         length_topic=args.length_topic, command_topic=args.command_topic,
                         axis=args.axis, max_gap_s=gap, progress=bar)
    with ExitStack() as outputs_done:  # both outputs, or neither (a failed plot keeps none)
        if args.output:
            tmp = outputs_done.enter_context(staged(args.output, overwrite=args.overwrite,
                                                    inputs=args.bags))
            tmp.write_text(params_text(ident, args.bags))
        if args.plot:
            write_plot(args.plot, lambda path: plot_identification(ident, str(path)),
                       overwrite=args.overwrite, inputs=args.bags)
    if args.json:
        print(json_text(ident.as_json()))
        return
    print(describe(ident))
    for o in outputs:
        print(f'wrote {o}')


def params_text(ident: Identification, bags: list[str]) -> str:
    """The ``smoother:`` params section, with a comment saying where it came from."""
    head = (f'# vib-smoother identify, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC, from '
            f'{", ".join(bags)}: {len(ident.segments)} free-swing segment(s)\n')
    body = {'smoother': {'ros__parameters': ident.params()}}
    return head + yaml.safe_dump(body, sort_keys=False)


def describe(ident: Identification) -> str:
    """Human-readable summary."""
    lines = [f'tuning: {ident.tuning}',
             f'frequency: {ident.frequency_hz:.5f} Hz'
             + ('' if ident.median_length_m is None else
                f' at the median recorded cable length {ident.median_length_m:.3f} m'),
             f'damping ratio: {ident.damping_ratio:.4f}']
    if ident.rigging_offset_m is not None:
        lines.append(f'rigging offset: {ident.rigging_offset_m:.3f} m '
                     f'(+/- {ident.rigging_offset_sd_m or 0.0:.3f} m)')
    if ident.second_frequency_hz is not None:
        lines.append(f'second mode: {ident.second_frequency_hz:.5f} Hz')
    if ident.second_length_m is not None:
        lines.append(f'double pendulum: rigging {ident.second_length_m:.3f} m, mass ratio '
                     f'{ident.mass_ratio:.3f}')
    lines += [f'note: {n}' for n in ident.notes]
    lines.append('segments:  t_start[s]  cable[m]  frequency[Hz]  damping')
    for s in ident.segments:
        cable = '-' if s.cable_length_m is None else f'{s.cable_length_m:.3f}'
        lines.append(f'  {s.bag}: {s.t_start_s:9.2f}  {cable:>8}  {s.frequency_hz:13.5f}'
                     f'  {s.damping_ratio:7.4f}')
    if ident.rating:
        lines.append('tuning in force, per move: residual swing measured / predicted by the '
                     'identified model [rad]')
        lines += [f'  {r["bag"]} move at {r["move_start_s"]:.1f} s: '
                  f'{r["measured_residual_rad"]:.4f} / {r["model_residual_rad"]:.4f}'
                  for r in ident.rating]
    return '\n'.join(lines)
