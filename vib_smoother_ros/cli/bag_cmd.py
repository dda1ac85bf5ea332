"""``vib-smoother replay``, ``report`` and ``play`` (the last needs ROS, imported on use)."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from vib_smoother_ros.cli.common import (
    CliError,
    add_max_gap_argument,
    add_output_arguments,
    add_overwrite_argument,
    add_params_argument,
    bag_output,
    json_text,
    max_gap_s,
    plot_file,
    progress_bar,
    topic_names,
    write_plot,
)
from vib_smoother_ros.plants.registry import PLANT_NAMES

if TYPE_CHECKING:
    import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommands."""
    p = sub.add_parser('replay', help='replay a bag offline through the smoother (and a plant)')
    p.add_argument('bag', help='input bag (rosbag2 directory, MCAP)')
    add_params_argument(p, 'ROS params file with smoother (and plant) sections', required=True)
    p.add_argument('--plant', choices=PLANT_NAMES, metavar='MODEL',
                   help='simulate this plant behind the smoother: ' + ', '.join(PLANT_NAMES))
    p.add_argument('--output', required=True, metavar='OUT_BAG', help='bag to write')
    add_max_gap_argument(p, 'messages')
    add_output_arguments(p)
    p.set_defaults(func=run_replay)

    p = sub.add_parser('report', help='swing figures per move of a replayed or recorded bag')
    p.add_argument('bag')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--plot', metavar='FILE.png', help='command, swing and cable length plot')
    add_output_arguments(p)
    p.set_defaults(func=run_report)

    p = sub.add_parser('play', help='publish a bag live over ROS 2 and optionally record',
                       description='Publish a bag live over ROS 2 at its timing, and optionally '
                       'record. Playing starts once every played topic has a listener and every '
                       'recorded topic exists, or after a discovery timeout. Ctrl-C or SIGTERM ends it, '
                       'closing a recording as a valid bag (exit 0); a second Ctrl-C exits 130 '
                       'at once.')
    p.add_argument('bag')
    p.add_argument('--rate', type=float, default=1.0, metavar='X',
                   help='playback speed factor, above 0 (default 1)')
    p.add_argument('--clock', action='store_true', help='publish /clock from the bag times')
    p.add_argument('--record', metavar='OUT_BAG', help='record topics to this bag')
    p.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                   help='topics to record (with --record)')
    p.add_argument('--play-topics', nargs='+', metavar='TOPIC',
                   help='bag topics to publish (default: all)')
    p.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                   help='publish a bag topic under another name')
    add_overwrite_argument(p)
    p.set_defaults(func=run_play)


def run_replay(args: argparse.Namespace) -> None:
    """Offline replay, deterministic, no DDS."""
    from vib_smoother_ros.bags.replay import replay

    gap = max_gap_s(args)
    bag_output(args.output, '--output')
    with progress_bar(args, 'replay') as bar:
        s = replay(args.bag, args.params, args.output, plant_model=args.plant,
                   overwrite=args.overwrite, max_gap_s=gap, progress=bar)
    for w in s.warnings:
        print(f'vib-smoother replay: warning: {w}', file=sys.stderr)
    refused = (f'; refused {s.refused_commands} command(s) and {s.refused_lengths} cable '
               'length(s)' if s.refused_commands or s.refused_lengths else '')
    print(f'replayed {s.inputs} input messages over {s.duration_s:.1f} s ({s.ticks} ticks); '
          f'wrote {s.written} messages to {args.output}{refused}')


def run_report(args: argparse.Namespace) -> None:
    """Print the per-move report; optionally plot."""
    from vib_smoother_ros.bags.report import format_report, plot_report, report

    plot_file(args.plot, overwrite=args.overwrite, inputs=[args.bag])
    with progress_bar(args, 'report') as bar:
        rep = report(args.bag, progress=bar)
    if args.plot:
        write_plot(args.plot, lambda path: plot_report(rep, path), overwrite=args.overwrite,
                   inputs=[args.bag])
    print(json_text(rep.summary) if args.json else format_report(rep))
    if args.plot and not args.json:
        print(f'plot written to {args.plot}')


def run_play(args: argparse.Namespace) -> None:
    """Live playback with optional recording; exits non-zero if anything was lost."""
    from vib_smoother_ros.nodes.player import play

    if not args.rate > 0.0:
        raise CliError(f'--rate must be positive, got {args.rate}')
    if args.topics and not args.record:
        raise CliError('--topics names what to record: give --record OUT_BAG as well')
    if args.record:
        bag_output(args.record, '--record', ' (OUT_BAG.mcap is the single-file copy written next '
                   'to it)')
    remap = {}
    for item in args.remap:
        src, sep, dst = item.partition(':=')
        if not sep:
            raise CliError(f'--remap takes FROM:=TO, got {item!r}')
        remap[src] = dst
    topic_names('--remap', [*remap, *remap.values()])
    topic_names('--topics', args.topics)
    topic_names('--play-topics', args.play_topics or [])
    result = play(args.bag, rate=args.rate, clock=args.clock, record=args.record,
                  record_topics=args.topics, play_topics=args.play_topics, remap=remap,
                  overwrite=args.overwrite)
    print(result.describe())
    if not result.lossless and not result.interrupted:
        raise CliError('messages were lost: ' + result.describe())
