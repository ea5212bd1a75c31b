"""Flat-top erf envelope of the paper's Eq. (4) and its time derivative (for DRAG).

E(tau) = (lambda/4) [1 + erf((tau - t0)/t_rise)] [1 + erf((t1 - tau)/t_rise)]
tau, t0, t1, t_rise in ns; lambda (the flat-top amplitude) in rad/ns.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np

__all__ = ["flat_top_erf", "flat_top_erf_derivative", "erf_for"]

_TWO_OVER_SQRT_PI = 2.0 / math.sqrt(math.pi)


def erf_for(xp: ModuleType):
    """The erf matching array module `xp` (scipy for numpy, jax.scipy for jax.numpy)."""
    if xp is np:
        from scipy.special import erf

        return erf
    from ..jax64 import jax  # noqa: F401 - 64-bit floats before jax.scipy
    from jax.scipy.special import erf

    return erf


def flat_top_erf(tau, amplitude, t0, t1, t_rise, xp: ModuleType = np):
    """Envelope E(tau) (rad/ns) of Eq. (4); tends to `amplitude` on the flat top."""
    erf = erf_for(xp)
    rise = 1.0 + erf((tau - t0) / t_rise)
    fall = 1.0 + erf((t1 - tau) / t_rise)
    return 0.25 * amplitude * rise * fall


def flat_top_erf_derivative(tau, amplitude, t0, t1, t_rise, xp: ModuleType = np):
    """dE/dtau (rad/ns^2), analytic."""
    erf = erf_for(xp)
    u0 = (tau - t0) / t_rise
    u1 = (t1 - tau) / t_rise
    d_rise = _TWO_OVER_SQRT_PI / t_rise * xp.exp(-u0 * u0)
    d_fall = -_TWO_OVER_SQRT_PI / t_rise * xp.exp(-u1 * u1)
    return 0.25 * amplitude * (d_rise * (1.0 + erf(u1)) + (1.0 + erf(u0)) * d_fall)
