"""``make demo``: the main job on the bundled example, live over real DDS.

Starts two smoother_node + plant_node pairs as processes, ``/shaped`` (shaping) and ``/raw``
(bypass: limits only), both listening to the operator's ``/cmd_vel``; plays the demo bag into
them at bag speed, records everything, then reports the same move unshaped against shaped and
writes ``out/demo`` (rosbag2 directory), ``out/demo.mcap`` (single MCAP file) and
``out/demo.png``.  The plants integrate the real elapsed time, so a loaded machine delays
samples without distorting the physics; the run's timing (late ticks of every node, from their
diagnostics) is reported, and a run whose timing degraded says so.  Every process it started
is ended, whatever happens.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, iter_messages
from vib_smoother_ros.bags.report import format_report, plot_report, report
from vib_smoother_ros.nodes.player import play

ROOT = Path(__file__).resolve().parents[2]
RECORD = ['/cmd_vel', '/shaped/cmd_vel_smoothed', '/shaped/joint_states', '/shaped/payload_pose',
          '/shaped/stop_distance', '/raw/cmd_vel_smoothed', '/raw/joint_states', '/diagnostics']
VIEW_START_S = 20.0  # the view's import and bind, on a loaded machine
NODES_START_S = 60.0  # the four nodes the demo starts, on a loaded machine (play's 10 s was too
# short once beside two busy processes on two cores)
LATE_LIMIT = 0.01  # more late ticks than this share is degraded timing


def _start(exe: str, args: list[str], log: Path) -> subprocess.Popen[bytes]:
    bindir = Path(sys.executable).parent
    with log.open('w') as fh:
        return subprocess.Popen([str(bindir / exe), '--ros-args', *args], stdout=fh,
                                stderr=subprocess.STDOUT, env=os.environ.copy())


def _start_view(port: int, log: Path) -> subprocess.Popen[bytes]:
    """``vib-smoother view`` on ``port``, logging to ``log``; its address line is echoed here."""
    with log.open('w') as fh:
        view = subprocess.Popen([str(Path(sys.executable).parent / 'vib-smoother'), 'view',
                                 '--port', str(port)], stdout=fh, stderr=subprocess.STDOUT,
                                env=os.environ.copy())
    end = time.monotonic() + VIEW_START_S
    while not (first := log.read_text().partition('\n')[0]) and view.poll() is None \
            and time.monotonic() < end:
        time.sleep(0.05)
    if not first.startswith('view: serving'):
        view.kill()
        raise BagError(f'the live view did not start: {first or "no output"}')
    print(f'demo: {first}', flush=True)
    return view


def timing(bag: Path) -> dict[str, tuple[int, int]]:
    """(late ticks, ticks) per node, from the last diagnostics each published."""
    out: dict[str, tuple[int, int]] = {}
    for m in iter_messages(bag, ['/diagnostics']):
        for _, name, _, values in codec.read_diagnostic_array(m.data):
            node = name.split(':')[0]
            if (name.endswith(': engine') and 'late_ticks' in values) or name.endswith(': simulation'):
                out[node] = (int(values['late_ticks']), int(values['ticks']))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the live demo; exit 0 on success, 2 on failure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--bag', default=str(ROOT / 'bags' / 'full_speed'))
    ap.add_argument('--params', default=str(ROOT / 'config' / 'bridge_crane.yaml'))
    ap.add_argument('--out', default=str(ROOT / 'out'))
    ap.add_argument('--overwrite', action='store_true', help='replace an earlier demo output')
    ap.add_argument('--view', type=int, nargs='?', const=8765, metavar='PORT',
                    help='also serve the live topics to Foxglove (vib-smoother view) on PORT '
                    '(default 8765)')
    args = ap.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    procs = []
    try:
        if args.view is not None:
            procs.append(_start_view(args.view, out / 'view.log'))
        for ns, mode in (('shaped', 'shaping'), ('raw', 'bypass')):
            common = ['--params-file', args.params, '-r', f'__ns:=/{ns}']
            procs.append(_start('plant_node', common, out / f'plant_{ns}.log'))
            procs.append(_start('smoother_node', [*common, '-r', 'cmd_vel:=/cmd_vel', '-p',
                                                  f'mode:={mode}'], out / f'smoother_{ns}.log'))
        print(f'demo: playing {args.bag} live through smoother+plant (/shaped) and limits-only '
              f'(/raw), recording to {out / "demo"} ...', flush=True)
        result = play(args.bag, record=out / 'demo', record_topics=RECORD,
                      play_topics=['/cmd_vel'], overwrite=args.overwrite,
                      discovery_timeout_s=NODES_START_S)
        print(f'demo: {result.describe()}')
        if result.interrupted:
            return 130
        if not result.lossless:  # a starved recorder: the figures below use what arrived
            print(f'demo: DEGRADED: the recording lost {result.lost} message(s) (the machine '
                  'was loaded); the report uses what was recorded', flush=True)
        late = timing(out / 'demo')
        degraded = {n: v for n, v in late.items() if v[1] and v[0] > LATE_LIMIT * v[1]}
        print('demo: timing: ' + ', '.join(
            f'{n} {lt} late tick(s)' + (f' of {t}' if t else '') for n, (lt, t) in
            sorted(late.items())) + ('; DEGRADED: the machine was loaded, figures may be off'
                                     if degraded else '; steady'))
        rep = report(out / 'demo')
        plot_report(rep, out / 'demo.png')
        print(format_report(rep))
        shaped = rep.summary['runs'].get('/shaped', {})
        for i, (red, m) in enumerate(zip(shaped.get('reduction', []), shaped.get('moves', []),
                                         strict=False)):
            if math.isnan(red):  # a move cut short, here or in /raw: no residual to compare
                continue
            print(f'demo: move {i + 1}: residual swing reduced by {100 * red:.1f} % '
                  f'for {m["delay_s"]:.2f} s of delay after release; the load stopped '
                  f'{m["stop_distance_m"]:.2f} m after the operator released the stick')
        print(f'demo: wrote {out / "demo"}, {out / "demo.mcap"} and {out / "demo.png"}')
        return 0
    except BagError as err:
        print(f'demo: error: {err}', file=sys.stderr)
        return 2
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == '__main__':
    sys.exit(main())
