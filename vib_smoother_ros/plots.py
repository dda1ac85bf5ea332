"""Figures a person would rather look at than read (matplotlib, Agg backend, no display)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib as mpl

mpl.use('Agg')
import matplotlib.pyplot as plt
import numpy as np

from vib_smoother_ros.shaping.analysis import damping_curve, sensitivity_curve
from vib_smoother_ros.types import AXES, G

if TYPE_CHECKING:
    from vib_smoother_ros.bags.identify import Identification
    from vib_smoother_ros.shaping.kernels import Kernel


def plot_sensitivity(kernels: list[Kernel], path: str, *, level: float = 0.05,
                     max_ratio: float = 3.0) -> None:
    """Residual vibration against omega/omega_m and against damping, as in Huang Figs. 2.4-2.9."""
    r = np.linspace(0.0, max_ratio, 1201)[1:]
    z = np.linspace(0.0, 0.3, 301)
    fig, (ax, az) = plt.subplots(1, 2, figsize=(12, 4.5), width_ratios=(2, 1))
    for i, k in enumerate(kernels):
        lw = 2.4 if i == 0 else 1.2
        label = f'{k.name} ({k.duration_s * k.frequency_hz:.3g} T)'
        ax.plot(r, 100 * sensitivity_curve(k, r), lw=lw, label=label)
        az.plot(z, 100 * damping_curve(k, z), lw=lw, label=k.name)
    for a in (ax, az):
        a.axhline(100 * level, color='k', ls='--', lw=0.8)
        a.grid(alpha=0.3)
        a.set_ylabel('residual vibration V [%]')
    ax.set_ylim(0, 100)
    ax.set_xlabel(r'normalised frequency $\omega/\omega_m$')
    ax.set_title(f'Sensitivity to frequency (dashed: {100 * level:g} % level)')
    ax.legend(fontsize=8)
    az.set_xlabel(r'actual damping ratio $\zeta$ (design $\zeta_m$ = '
                  f'{kernels[0].damping_ratio:g})')
    az.set_ylim(0, 30)
    az.set_title('Sensitivity to damping at the design frequency')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_runs(runs: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], path: str, *,
              title: str, swing_unit: str = 'rad') -> None:
    """Command (every active axis) and swing over time for one or more runs, stacked."""
    fig, (ac, asw) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for label, t, cmd, swing in runs:
        active = [i for i in range(6) if np.any(cmd[:, i] != 0.0)]
        for i in active:
            ac.step(t, cmd[:, i], where='post', label=f'{label}: {AXES[i]}')
        asw.plot(t, swing, label=label)
    ac.set_ylabel('command to the drive')
    ac.legend(fontsize=8)
    ac.grid(alpha=0.3)
    asw.set_ylabel(f'swing magnitude [{swing_unit}]')
    asw.set_xlabel('time [s]')
    asw.legend(fontsize=8)
    asw.grid(alpha=0.3)
    ac.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_identification(ident: Identification, path: str, *, segments_shown: int = 4) -> None:
    """identify's picture: the fits of the first free-swing segments (left) and the frequency
    law across the recorded cable lengths (right): g / omega_n^2 against L, the line L + offset.
    """
    shown = list(zip(ident.segments, ident.traces, strict=True))[:segments_shown]
    fig = plt.figure(figsize=(13, 2.2 + 1.6 * max(len(shown), 1)))
    grid = fig.add_gridspec(max(len(shown), 1), 2, width_ratios=(2, 1))
    for i, (seg, (t, y, fit)) in enumerate(shown):
        ax = fig.add_subplot(grid[i, 0])
        ax.plot(t, y, lw=0.6, color='0.6', label='measured')
        ax.plot(t, fit, lw=1.2, color='C0', label='fit')
        where = '' if seg.cable_length_m is None else f', L = {seg.cable_length_m:.2f} m'
        second = ('' if seg.second_frequency_hz is None else
                  f', second mode {seg.second_frequency_hz:.4f} Hz')
        ax.set_title(f'{seg.t_start_s:.1f} s{where}: {seg.frequency_hz:.4f} Hz, '
                     f'zeta {seg.damping_ratio:.4f}{second}', fontsize=9)
        ax.set_ylabel('swing [as recorded]')
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(fontsize=8, loc='upper right')
        if i == len(shown) - 1:
            ax.set_xlabel('time in the segment [s]')
    law = fig.add_subplot(grid[:, 1])
    lengths = [s.cable_length_m for s in ident.segments]
    if all(x is not None for x in lengths):
        ell = np.array(lengths, dtype=np.float64)
        eff = G / (2 * np.pi * np.array([s.frequency_hz for s in ident.segments])) ** 2
        law.plot(ell, eff, 'o', label=r'segments: $g/\omega_n^2$')
        line = np.linspace(ell.min(), ell.max(), 2)
        if ident.rigging_offset_m is not None:
            law.plot(line, line + ident.rigging_offset_m, '-',
                     label=f'L + {ident.rigging_offset_m:.3f} m')
        law.plot(line, line, ':', color='0.5', label='L (no offset)')
        law.set_xlabel('recorded cable length L [m]')
        law.set_ylabel('equivalent pendulum length [m]')
        law.legend(fontsize=8)
    else:
        f = [s.frequency_hz for s in ident.segments]
        law.plot(range(1, len(f) + 1), f, 'o')
        law.axhline(ident.frequency_hz, color='C1', label=f'{ident.frequency_hz:.4f} Hz')
        law.set_xlabel('segment')
        law.set_ylabel('undamped frequency [Hz]')
        law.legend(fontsize=8)
    law.grid(alpha=0.3)
    law.set_title(f'tuning: {ident.tuning}', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
