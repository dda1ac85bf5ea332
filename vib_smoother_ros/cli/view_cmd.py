"""``vib-smoother view``: serve the live ROS topics to the Foxglove app (needs ROS and the
``view`` extra, foxglove-sdk; both are imported only when the subcommand runs)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import argparse

DEFAULT_PORT = 8765
MAX_PORT = 65535  # the highest TCP port


def register(sub: Any) -> None:
    """Add the ``view`` subcommand."""
    p = sub.add_parser('view', help='serve live ROS topics over the Foxglove WebSocket protocol',
                       description='Serve the live ROS topics over the Foxglove WebSocket '
                       'protocol (foxglove-sdk) until Ctrl-C or SIGTERM (exit 0); connect the '
                       'Foxglove app to '
                       'ws://localhost:PORT and open the package layout.')
    p.add_argument('--port', type=int, default=DEFAULT_PORT,
                   help=f'WebSocket port, 0 to {MAX_PORT} (default {DEFAULT_PORT}; 0 picks a free '
                   'one)')
    p.add_argument('--host', default='127.0.0.1',
                   help='address to listen on (default 127.0.0.1: this machine only)')
    p.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                   help='serve only these topics (default: every topic with a known type)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Run the view until Ctrl-C; one line and exit 2 if it cannot serve."""
    from vib_smoother_ros.cli.common import CliError, topic_names

    if not 0 <= args.port <= MAX_PORT:
        raise CliError(f'--port must be 0..{MAX_PORT}, got {args.port}')
    topic_names('--topics', args.topics)  # rclpy's validator: ROS from here on
    from vib_smoother_ros.nodes.view import ViewError, serve

    try:
        serve(port=args.port, host=args.host, topics=args.topics)
    except ViewError as err:
        raise CliError(str(err)) from None
