"""Independent integrators for the plant tests: DOP853 (scipy's solve_ivp) command by command,
and classical RK4 written out in Python over a plant's ``rhs``."""

import numpy as np
from scipy.integrate import solve_ivp

from vib_smoother_ros.plants.simulate import simulate


def dop853_error(plant, cmd, rate, measure=None):
    """The plant's own RK4 trace over the commands (held for 1/rate s each), and the largest
    difference of ``measure(state)`` (default: the swing measure; a tuple for several) between
    it and DOP853 at rtol 1e-11 from the same start."""
    measure = measure or plant.swing
    tr = simulate(plant, cmd, rate)
    x = plant.initial_state()
    err = 0.0
    for k, c in enumerate(cmd):
        sol = solve_ivp(lambda tt, xx, c=c: plant.rhs(tt, xx, c), (k / rate, (k + 1) / rate), x,
                        method='DOP853', rtol=1e-11, atol=1e-13)
        x = sol.y[:, -1]
        err = max(err, float(np.max(np.abs(np.subtract(measure(x), measure(tr.x[k + 1]))))))
    return tr, err


def rk4_step(f, t, x, h):
    """One classical Runge-Kutta step of size ``h`` [s] of x' = f(t, x)."""
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
