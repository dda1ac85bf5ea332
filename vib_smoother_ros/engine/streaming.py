r"""Scatter-form streaming of one axis through a kernel that may change at every tick.

Each input increment :math:`\Delta u_k = u_k - u_{k-1}` is spread into the future with the kernel
in force *when it arrived* (docs/theory.md 4.2).  A kernel is run as a cascade of stages, one per
factor; each stage is itself a scatter stage with unit gain, so

* the output reaches the input's value exactly once every stage has drained (each stage passes on
  exactly the increments it received), whatever retunes happened meanwhile;
* a retune never steps the output: it starts a new pipeline for *later* increments, while each
  earlier one finishes, through every stage, with the kernel it arrived under (retuning a
  cascade in place would re-spread what is still between its stages);
* with a fixed kernel the cascade is the FIR filter :func:`~.discretize.fir_taps` (an ``lfilter``
  with those taps is the test oracle).

Every stage also keeps the zeroth and first moments of the increments it still has to emit,
about the current tick (:attr:`_Stage.q0`, :attr:`_Stage.q1`), updated in O(1) per tick.  Moments
add under convolution, so :meth:`Pipeline.pending_moments` gives exactly how much output is still
on its way and when -- the engine's stop prediction and distance accounting (docs/theory.md 4.3).

Cost per tick and stage is O(1) for undamped boxes -- every smoother of a crane, whose kernels
reach tens of thousands of taps -- because a box with taps ``[e, i, ..., i, e]`` is scattered as
four rate events and a running sum (kept in double-double so the sum returns to zero exactly after
each increment has passed).  Impulse shapers scatter their few taps directly.  Damped boxes scatter
all their taps, O(taps) per changed input; damped designs are short (flexible links), so this is
one case whose cost grows with the kernel.  The other is the look-ahead while the hoist moves
(docs/theory.md 4.6): one tap stage whose taps are replaced (:meth:`Pipeline.retap`) before each
increment, warped along the cable's predicted course, so each increment leaves with its own; what
is pending can be re-placed (:meth:`Pipeline.place`) when the course changes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.shaping.discretize import discretize_factor, undamped_box_params
from vib_smoother_ros.shaping.kernels import Box

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.kernels import Factor, Kernel
    from vib_smoother_ros.types import FloatArray


class _BoxStage:
    """Undamped box ``[e, i, ..., i, e]`` over ``n + 1`` ticks as rate events and a running sum."""

    __slots__ = ('c', 'e', 'ev', 'hi', 'i', 'lo', 'n', 'q0', 'q1', 'size', 'until')

    def __init__(self, params: tuple[int, float, float], size: int) -> None:
        self.size = size
        self.ev = [0.0] * size
        self.hi = 0.0
        self.lo = 0.0
        self.until = -1  # last tick with a pending event
        self.q0 = self.q1 = 0.0
        self.n, self.e, self.i = params
        self.c = self.n / 2.0  # centroid of the symmetric taps [ticks]

    @property
    def support(self) -> int:
        return self.n + 1

    def push(self, t: int, d: float) -> None:
        a = d * self.e
        b = d * self.i - a
        ev, s = self.ev, self.size
        ev[t % s] += a
        ev[(t + 1) % s] += b
        ev[(t + self.n) % s] -= b
        ev[(t + self.n + 1) % s] -= a
        self.until = max(self.until, t + self.n + 1)

    def pop(self, t: int) -> float:
        if t > self.until:  # every increment has passed: the rate is exactly zero
            self.hi = self.lo = self.q0 = self.q1 = 0.0
            return 0.0
        k = t % self.size
        x = self.ev[k]
        if x != 0.0:
            self.ev[k] = 0.0
            s = self.hi + x  # TwoSum: hi + lo holds the rate to double-double precision
            bp = s - self.hi
            self.lo += (self.hi - (s - bp)) + (x - bp)
            self.hi = s
        return self.hi + self.lo


class _TapStage:
    """Any other factor: its non-zero taps scattered into a ring of pending output increments."""

    __slots__ = ('c', 'offsets', 'q0', 'q1', 'ring', 'size', 'taps', 'until', 'weights')

    def __init__(self, taps: FloatArray, size: int) -> None:
        self.size = size
        self.ring = np.zeros(size)
        self.q0 = self.q1 = 0.0
        self.until = -1
        self._set(taps)

    def _set(self, taps: FloatArray) -> None:
        self.taps = taps
        nz = np.flatnonzero(taps)
        self.offsets = nz
        self.weights = taps[nz]
        self.c = float(np.dot(nz.astype(np.float64), self.weights) / self.weights.sum())

    @property
    def support(self) -> int:
        return int(self.offsets[-1]) + 1

    def retap(self, t: int, taps: FloatArray) -> None:
        """Taps for increments pushed from tick ``t`` on; what is pending stays where it is."""
        support = taps.size + 2
        if support > self.size:  # re-place the pending ticks t ... t + size - 1 in a longer ring
            ticks = t + np.arange(self.size)
            ring = np.zeros(support)
            ring[ticks % support] = self.ring[ticks % self.size]
            self.ring, self.size = ring, support
        self._set(taps)

    def pending(self, t: int) -> FloatArray:
        """Output increments still to come at ticks t, t + 1, ... up to the last one."""
        if t > self.until:
            return np.zeros(0)
        return self.ring[np.arange(t, self.until + 1) % self.size]

    def place(self, t: int, pending: FloatArray) -> None:
        """``pending`` becomes what is to come at ticks t, t + 1, ...; the moments follow (about
        tick t - 1, as between two steps)."""
        if pending.size + 2 > self.size:
            self.size = pending.size + 2
            self.ring = np.zeros(self.size)
        else:
            self.ring[:] = 0.0
        self.ring[np.arange(t, t + pending.size) % self.size] = pending
        self.until = t + pending.size - 1
        self.q0 = float(pending.sum())
        self.q1 = float(np.dot(np.arange(1, pending.size + 1), pending))

    def push(self, t: int, d: float) -> None:
        self.ring[(t + self.offsets) % self.size] += d * self.weights
        self.until = max(self.until, t + int(self.offsets[-1]))

    def pop(self, t: int) -> float:
        if t > self.until:
            self.q0 = self.q1 = 0.0
        k = t % self.size
        x = float(self.ring[k])
        self.ring[k] = 0.0
        return x


Stage = _BoxStage | _TapStage


def _stage_spec(factor: Factor, rate_hz: float) -> tuple[int, float, float] | FloatArray:
    params = undamped_box_params(factor, rate_hz) if isinstance(factor, Box) else None
    return params if params is not None else discretize_factor(factor, rate_hz).taps


def _spec_support(spec: tuple[int, float, float] | FloatArray) -> int:
    return spec[0] + 1 if isinstance(spec, tuple) else len(spec)


class Pipeline:
    """One kernel structure (a cascade of stages) carrying increments to the output.

    Parameters
    ----------
    kernel : Kernel
        The kernel in force for increments pushed from now on.
    rate_hz : float
        Tick rate [Hz].
    taps : array, optional
        One tap stage with these taps instead of the kernel's factors: a kernel warped along the
        hoist's course (``warped``), whose taps :meth:`retap` may replace at any tick.
    """

    __slots__ = ('after', 'busy_until', 'kernel', 'rate_hz', 'stages', 'tails', 'warped')

    def __init__(self, kernel: Kernel, rate_hz: float, taps: FloatArray | None = None) -> None:
        self.rate_hz = rate_hz
        self.kernel = kernel
        self.warped = taps is not None
        specs = ([taps] if taps is not None
                 else [_stage_spec(f, rate_hz) for f in kernel.factors])
        self.stages: list[Stage] = []
        for spec in specs:
            size = _spec_support(spec) + 2
            self.stages.append(_BoxStage(spec, size) if isinstance(spec, tuple)
                               else _TapStage(spec, size))
        self.busy_until = -1
        self._measure_stages()

    def _measure_stages(self) -> None:
        """Per stage: ticks until an increment entering it has left the last stage, and the
        centroid [ticks] of the stages after it."""
        st = self.stages
        self.tails = [sum(s.support - 1 for s in st[j:]) for j in range(len(st))]
        self.after = [sum(s.c for s in st[j + 1:]) for j in range(len(st))]

    def _warped_stage(self) -> _TapStage:
        stage = self.stages[0]
        if not (self.warped and isinstance(stage, _TapStage)):
            msg = 'only a warped pipeline takes new taps or re-placed output'
            raise TypeError(msg)
        return stage

    def retap(self, t: int, taps: FloatArray) -> None:
        """A warped pipeline's taps for the increments pushed from tick ``t`` on."""
        stage = self._warped_stage()
        if taps is not stage.taps:  # the same warp (a still cable): nothing to redo
            stage.retap(t, taps)
            self._measure_stages()

    def pending(self, t: int) -> FloatArray:
        """A warped pipeline's output increments still to come at ticks t, t + 1, ... (call
        between steps: before :meth:`step` of tick ``t``)."""
        return self._warped_stage().pending(t)

    def emitting(self, t: int) -> bool:
        """Whether a warped pipeline has output still to come at tick ``t`` or later (between
        steps; :meth:`pending` not empty)."""
        return self._warped_stage().until >= t

    def place(self, t: int, pending: FloatArray) -> None:
        """Replace what a warped pipeline has still to emit from tick ``t`` on (between steps)."""
        stage = self._warped_stage()
        stage.place(t, pending)
        self.busy_until = stage.until

    @property
    def delay_ticks(self) -> float:
        """Mean delay of the kernel now in force [ticks] (stage centroids add)."""
        return sum(s.c for s in self.stages)

    def step(self, t: int, d: float) -> float:
        """Push increment ``d`` at tick ``t`` and return the output increment of tick ``t``."""
        for stage, tail in zip(self.stages, self.tails, strict=True):
            stage.q1 -= stage.q0  # the moments' origin moves to tick t
            if d != 0.0:
                stage.push(t, d)
                stage.q0 += d
                stage.q1 += d * stage.c
                if t + tail > self.busy_until:
                    self.busy_until = t + tail
            d = stage.pop(t)
            stage.q0 -= d
        return d

    def pending_moments(self) -> tuple[float, float]:
        r"""Moments :math:`(\sum_m z_m, \sum_m m z_m)` of the output increments :math:`z_m` still to
        come at ticks :math:`t + m`, :math:`m \ge 1`, if nothing more is pushed and the kernel
        stays as it is (docs/theory.md 4.3)."""
        m0 = m1 = 0.0
        for stage, after in zip(self.stages, self.after, strict=True):
            m0 += stage.q0
            m1 += stage.q1 + stage.q0 * after
        return m0, m1

    def idle(self, t: int) -> bool:
        """True once nothing pushed before tick ``t`` is still on its way.

        ``busy_until`` is the last tick with output; a box stage's closing event (its rate
        returning to zero) comes one tick later, so idle starts one tick after that: only then
        are the rings empty and the running sums zero, and ticks may be skipped.
        """
        return t > self.busy_until + 1
