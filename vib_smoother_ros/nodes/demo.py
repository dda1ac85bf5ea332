"""``make demo``: the main job on the bundled example, live over real DDS.

Starts two smoother_node + plant_node pairs as processes, ``/shaped`` (shaping) and ``/raw``
(bypass: limits only), both listening to the operator's ``/cmd_vel``; plays the demo bag into
them at bag speed, records everything, then reports the same move unshaped against shaped and
writes ``out/demo`` (rosbag2 directory), ``out/demo.mcap`` (single MCAP file) and
``out/demo.png``.  Every process it started is ended, whatever happens.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path

from vib_smoother_ros.bags.io import BagError
from vib_smoother_ros.bags.report import format_report, plot_report, report
from vib_smoother_ros.nodes.player import play

ROOT = Path(__file__).resolve().parents[2]
RECORD = ['/cmd_vel', '/shaped/cmd_vel_smoothed', '/shaped/joint_states', '/shaped/payload_pose',
          '/raw/cmd_vel_smoothed', '/raw/joint_states', '/diagnostics']


def _start(exe: str, args: list[str], log: Path) -> subprocess.Popen[bytes]:
    bindir = Path(sys.executable).parent
    with log.open('w') as fh:
        return subprocess.Popen([str(bindir / exe), '--ros-args', *args], stdout=fh,
                                stderr=subprocess.STDOUT, env=os.environ.copy())


def main(argv: list[str] | None = None) -> int:
    """Run the live demo; exit 0 on success, 2 on failure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--bag', default=str(ROOT / 'bags' / 'full_speed'))
    ap.add_argument('--params', default=str(ROOT / 'config' / 'bridge_crane.yaml'))
    ap.add_argument('--out', default=str(ROOT / 'out'))
    args = ap.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    procs = []
    try:
        for ns, mode in (('shaped', 'shaping'), ('raw', 'bypass')):
            common = ['--params-file', args.params, '-r', f'__ns:=/{ns}']
            procs.append(_start('plant_node', common, out / f'plant_{ns}.log'))
            procs.append(_start('smoother_node', [*common, '-r', 'cmd_vel:=/cmd_vel', '-p',
                                                  f'mode:={mode}'], out / f'smoother_{ns}.log'))
        print(f'demo: playing {args.bag} live through smoother+plant (/shaped) and limits-only '
              f'(/raw), recording to {out / "demo"} ...', flush=True)
        result = play(args.bag, record=out / 'demo', record_topics=RECORD,
                      play_topics=['/cmd_vel'])
        print(f'demo: {result.describe()}')
        if not result.lossless:
            return 2
        rep = report(out / 'demo')
        plot_report(rep, str(out / 'demo.png'))
        print(format_report(rep))
        shaped = rep.summary['runs'].get('/shaped', {})
        for i, (red, m) in enumerate(zip(shaped.get('reduction', []), shaped.get('moves', []),
                                         strict=False)):
            print(f'demo: move {i + 1}: residual swing reduced by {100 * red:.1f} % '
                  f'for {m["added_delay_s"]:.2f} s of added delay')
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
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == '__main__':
    sys.exit(main())
