"""Parameter sweeps: every bag of a corpus replayed under every combination of a grid.

One run is :func:`~vib_smoother_ros.bags.replay.replay` (the one driver, with the plant if one
is named) into a scratch bag, then :func:`~vib_smoother_ros.bags.report.report` of it: the same
figures as ``replay`` followed by ``report``.  Runs are independent, so they go to a local
process pool or a Dask cluster; results are keyed by their place in the grid, so the figures
and their order are the same whatever runs them.  A bag that cannot be replayed becomes one
row with ``error`` set, never an abort.
"""

from __future__ import annotations

import itertools
import logging
import math
import signal
import tempfile
import threading
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from vib_smoother_ros.bags.io import BagError
from vib_smoother_ros.bags.replay import replay
from vib_smoother_ros.bags.report import report
from vib_smoother_ros.codec import DecodeError
from vib_smoother_ros.engine.config import ConfigError
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.params_file import ParamsFileError
from vib_smoother_ros.plants.simulate import DivergenceError
from vib_smoother_ros.types import MAX_GAP_S

if TYPE_CHECKING:
    import multiprocessing.process
    from collections.abc import Callable, Iterable, Iterator, Sequence
    from multiprocessing.connection import Connection

    from vib_smoother_ros.params import Value

METRICS: Final = ('residual_swing_rad', 'peak_swing_rad', 'delay_s', 'settle_s', 'distance_m')
"""The per-move figures a sweep keeps (report's names and units)."""
RUN_ERRORS: Final = (BagError, ConfigError, ParamError, ParamsFileError, OSError, DecodeError,
                     DivergenceError)
RESULT_FILES: Final = frozenset({'results.csv', 'results.json', 'pareto.png'})
"""What a sweep writes into its output folder."""


class WorkerDiedError(RuntimeError):
    """A local worker ended unasked (killed, out of memory): its run's result is lost."""


def is_sweep_dir(path: Path) -> bool:
    """True for a sweep's output folder: results.json, and no entry but the files of
    :data:`RESULT_FILES` (``--overwrite`` replaces only such a folder, so no user data with it)."""
    return path.is_dir() and (path / 'results.json').is_file() and all(
        p.is_file() and p.name in RESULT_FILES for p in path.iterdir())


@dataclass(frozen=True, slots=True)
class Job:
    """One replay: a bag under one combination of grid values."""

    index: int
    bag: str
    combo: tuple[tuple[str, Value], ...]
    params_files: tuple[str, ...]
    plant: str | None
    max_gap_s: float = MAX_GAP_S


def _is_bag(path: Path) -> bool:
    """A rosbag2 folder, or a single MCAP file (what ``replay`` reads)."""
    return (path / 'metadata.yaml').is_file() or (path.is_file() and path.suffix == '.mcap')


def bags_under(paths: Iterable[str | Path], skipped: list[Path] | None = None) -> list[Path]:
    """The bags named, a folder standing for the bags directly inside it (sorted); what else
    such a folder holds (not hidden) is appended to ``skipped``.

    Raises
    ------
    BagError
        For a path that is neither a bag nor a folder holding one.
    """
    out: list[Path] = []
    for p in map(Path, paths):
        if _is_bag(p):
            out.append(p)
            continue
        entries = sorted(p.iterdir()) if p.is_dir() else []
        inner = [q for q in entries if _is_bag(q)]
        if not inner:
            raise BagError(f'{p}: not a bag (no metadata.yaml, not .mcap) nor a folder of bags')
        out += inner
        if skipped is not None:
            skipped += [q for q in entries if q not in inner and not q.name.startswith('.')]
    return out


def jobs(bags: Sequence[Path], grid: Sequence[tuple[str, Sequence[Value]]],
         params_files: tuple[str, ...], plant: str | None, max_gap_s: float = MAX_GAP_S
         ) -> list[Job]:
    """Every bag under every combination, bags outermost, the grid in the order given; each
    replay refuses a gap between messages longer than ``max_gap_s`` [s]."""
    names = [n for n, _ in grid]
    combos = [tuple(zip(names, values, strict=True))
              for values in itertools.product(*(v for _, v in grid))]
    return [Job(i, str(b), c, params_files, plant, max_gap_s)
            for i, (b, c) in enumerate(itertools.product(bags, combos))]


def run_job(job: Job) -> list[dict[str, Any]]:
    """The rows of one run: one per move, or one carrying the error."""
    base: dict[str, Any] = {'bag': job.bag, **dict(job.combo)}
    with tempfile.TemporaryDirectory(prefix='vib-sweep-') as tmp:
        out = Path(tmp) / 'run'
        try:
            replay(job.bag, job.params_files, out, plant_model=job.plant,
                   overrides=dict(job.combo), max_gap_s=job.max_gap_s)
            moves = report(out).summary['runs']['/']['moves']
        except RUN_ERRORS as err:  # (the scratch bag is named as what it is: the replayed bag)
            why = str(err).splitlines()[0].replace(str(out), f'{job.bag} (replayed)')
            return [{**base, 'move': None, **dict.fromkeys(METRICS, math.nan), 'cut_short': None,
                     'error': why}]
    return [{**base, 'move': k, **{m: move[m] for m in METRICS}, 'cut_short': move['cut_short'],
             'error': ''} for k, move in enumerate(moves, start=1)]


@contextmanager
def _workers_deaf_to_ctrl_c() -> Iterator[None]:
    """Processes started in this block ignore SIGINT: a terminal's Ctrl-C goes to the whole
    process group, and a worker still importing would print its traceback; the sweep handles it
    and ends its workers.  An ignored signal survives exec, and Python leaves it ignored at
    start-up."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _serve(conn: Connection) -> None:
    """A local worker: runs each job it is sent until it is sent None; a run that raises (a bug:
    run_job turns bad input into error rows) is sent back as its traceback, and the worker ends."""
    while True:
        try:
            job = conn.recv()
        except EOFError:  # the sweep has gone
            return
        if job is None:
            return
        try:
            conn.send((job, run_job(job)))
        except Exception:
            conn.send((job, traceback.format_exc()))
            return


def _died(proc: multiprocessing.process.BaseProcess) -> WorkerDiedError:
    """The error for a local worker that ended unasked (its exit code once it is reaped)."""
    proc.join()
    return WorkerDiedError(f'a worker ended unexpectedly (exit code {proc.exitcode}: killed, or '
                           'out of memory?)')


def run_local(todo: Sequence[Job], workers: int, done: Callable[[Job, list[dict[str, Any]]], None]
              ) -> None:
    """Run on this machine: inline for one worker, else on ``workers`` processes, each sent its
    next job when it returns its last.  A Ctrl-C (or any error) kills them at once: the runs
    under way are lost either way.

    Each worker has its own pipe, and the sweep waits on the pipes and the processes alike, so a
    worker that dies ends the sweep (multiprocessing's Pool, used before, started another and
    waited for the lost result without end).

    Raises
    ------
    WorkerDiedError
        When a worker ends unasked.
    RuntimeError
        When a run raises (a bug; with the run's traceback).
    """
    if workers <= 1:
        for job in todo:
            done(job, run_job(job))
        return
    import multiprocessing
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context('spawn')
    procs: dict[Connection, multiprocessing.process.BaseProcess] = {}
    pending = iter(todo)
    try:
        with _workers_deaf_to_ctrl_c():
            for _ in range(min(workers, len(todo))):
                mine, theirs = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(theirs,), daemon=True)
                proc.start()
                theirs.close()
                procs[mine] = proc
        busy = set()
        for conn in procs:
            conn.send(next(pending))
            busy.add(conn)
        while busy:
            ready = set(wait([*busy, *(procs[c].sentinel for c in busy)]))
            for conn in [c for c in busy if c in ready or procs[c].sentinel in ready]:
                try:
                    job, rows = conn.recv()
                except EOFError:
                    raise _died(procs[conn]) from None
                if isinstance(rows, str):
                    raise RuntimeError(f'a run of {job.bag} failed in a sweep worker:\n{rows}')
                done(job, rows)
                nxt = next(pending, None)
                try:
                    conn.send(nxt)
                except BrokenPipeError:
                    raise _died(procs[conn]) from None
                if nxt is None:
                    busy.discard(conn)
    except BaseException:
        for proc in procs.values():
            proc.kill()
        raise
    finally:
        for conn, proc in procs.items():
            proc.join()
            conn.close()


def run_dask(todo: Sequence[Job], address: str, workers: int,
             done: Callable[[Job, list[dict[str, Any]]], None]) -> None:
    """Run on a Dask distributed cluster: ``local`` starts a LocalCluster of ``workers``
    single-threaded processes, anything else is a scheduler's address.

    Raises
    ------
    ImportError
        When Dask's distributed scheduler is not installed (an optional extra).
    """
    from dask.distributed import Client, LocalCluster, as_completed

    if address == 'local':
        with _workers_deaf_to_ctrl_c():
            cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)  # (its warnings on a Ctrl-C)
        client = Client(cluster)
    else:
        cluster, client = None, Client(address, timeout='10s')
    try:
        futures = client.map(run_job, todo, pure=False)
        by_key = {f.key: job for f, job in zip(futures, todo, strict=True)}
        for fut in as_completed(futures):
            done(by_key[fut.key], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def ordered(results: dict[int, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """The rows in job order (the order ``jobs`` made them), whatever order they finished in."""
    return [row for i in sorted(results) for row in results[i]]


def summary(rows: Sequence[dict[str, Any]], names: Sequence[str]
            ) -> list[tuple[tuple[Value, ...], float, float]]:
    """Per combination (in grid order): the median delay [s] and the median residual swing
    [rad, or m] over every move of every bag that replayed, but the moves cut short (the next
    move began before the drive came to rest: they show neither)."""
    import numpy as np

    groups: dict[tuple[Value, ...], list[tuple[float, float]]] = {}
    for r in rows:
        key = tuple(r[n] for n in names)
        groups.setdefault(key, [])
        if not r['error'] and not r['cut_short']:
            groups[key].append((r['delay_s'], r['residual_swing_rad']))
    return [(k, float(np.median([d for d, _ in v])), float(np.median([s for _, s in v])))
            for k, v in groups.items() if v]


def pareto(points: Sequence[tuple[Any, float, float]]) -> list[tuple[Any, float, float]]:
    """The points no other beats on both delay and residual (sorted by delay)."""
    front = [p for p in points if not any(
        q[1] <= p[1] and q[2] <= p[2] and (q[1] < p[1] or q[2] < p[2]) for q in points)]
    return sorted(front, key=lambda p: p[1])


def plot_pareto(rows: Sequence[dict[str, Any]], names: Sequence[str], png: str | Path) -> None:
    """Added delay against residual swing, one point per combination, the front joined."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    points = summary(rows, names)
    front = pareto(points)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    if not points:
        ax.text(0.5, 0.5, 'no move to plot: every run failed, or every move was cut short\n'
                '(see results.csv)', transform=ax.transAxes, ha='center', va='center')
    ax.scatter([p[1] for p in points], [p[2] for p in points], color='tab:blue', zorder=2,
               label='combination (median over bags and moves)')
    ax.plot([p[1] for p in front], [p[2] for p in front], color='tab:orange', marker='o',
            zorder=3, label='Pareto front')
    for key, d, s in points:
        ax.annotate(', '.join(f'{n}={v}' for n, v in zip(names, key, strict=True)), (d, s),
                    textcoords='offset points', xytext=(4, 4), fontsize=7)
    ax.set_xlabel('added delay after the operator released [s]')
    ax.set_ylabel('residual swing [rad, or m]')
    if all(p[2] > 0 for p in points):
        ax.set_yscale('log')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    ax.set_title('sweep: residual swing against delay')
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
