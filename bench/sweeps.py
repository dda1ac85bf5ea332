"""Sweep throughput: the same corpus and grid inline, on two local processes and on a Dask
LocalCluster of two workers, interleaved; speed-ups are ratios within one run."""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from vib_smoother_ros.bags.scenarios import Scenario, _constant_length, _profile, write_scenario
from vib_smoother_ros.bags.sweep import bags_under, jobs, ordered, run_dask, run_local

ROOT = Path(__file__).resolve().parents[1]
BAGS = ('full_speed', 'inching', 'diagonal', 'hoist_travel')


def throughput(quick: bool) -> dict[str, Any]:
    """Runs per second and the figures' equality for each executor (median of repetitions);
    ``quick``: one 5-second bag."""
    with tempfile.TemporaryDirectory() as tmp:
        if quick:
            bags = [write_scenario(Scenario('short', 'bridge_crane', 'one move', _profile(
                5.0, (0.5, 2.0, 0, 0.5)), _constant_length(5.0, 5.0)), Path(tmp))]
        else:
            bags = bags_under([ROOT / 'bags' / b for b in BAGS])
        return _throughput(bags, quick)


def _throughput(bags: list[Path], quick: bool) -> dict[str, Any]:
    grid = [('shaper', ['zv', 'two-piece'])] if quick else [
        ('shaper', ['zv', 'ei', 'two-piece']), ('damping_ratio', [0.0, 0.05])]
    todo = jobs(bags, grid, (str(ROOT / 'config' / 'bridge_crane.yaml'),), 'bridge_crane')
    executors = {'inline (1 worker)': lambda done: run_local(todo, 1, done),
                 'process pool, 2 workers': lambda done: run_local(todo, 2, done),
                 'Dask LocalCluster, 2 workers': lambda done: run_dask(todo, 'local', 2, done)}
    walls: dict[str, list[float]] = {k: [] for k in executors}
    figures: dict[str, list[dict[str, Any]]] = {}
    for _ in range(1 if quick else 2):
        for name, run in executors.items():
            results: dict[int, list[dict[str, Any]]] = {}
            t0 = time.perf_counter()
            run(lambda job, rows, results=results: results.__setitem__(job.index, rows))
            walls[name].append(time.perf_counter() - t0)
            figures[name] = ordered(results)
    base = statistics.median(walls['inline (1 worker)'])
    serialised = {k: json.dumps(v) for k, v in figures.items()}  # NaN (not settled) == NaN
    first = next(iter(serialised.values()))
    rows = [{'executor': k, 'runs': len(todo), 'wall_s': statistics.median(v),
             'runs_per_s': len(todo) / statistics.median(v),
             'speedup': base / statistics.median(v),
             'identical': serialised[k] == first} for k, v in walls.items()]
    return {'bags': len(bags), 'combinations': len(todo) // len(bags), 'rows': rows}
