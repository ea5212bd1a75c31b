"""Linear polarisability of a bare Duffing transmon (numpy, or jax.numpy for gradients).

A tone E cos(w t) far from the transmon's transitions displaces <a_q + a_q^dag> by -x_s(w) E in
level s (linear response, no RWA); through the coupling g (a_q + a_q^dag)(a_r + a_r^dag) the
resonator then sees -g x_s E cos(w t) X_r. Units: f in GHz, x_s in ns.
"""

from __future__ import annotations

import numpy as np

from ..conventions import TWO_PI

__all__ = ["polarisability"]


def polarisability(device, qubit: str, level: int, frequency, xp=np):
    """x_s(w) = sum_m |<m|a+a^dag|s>|^2 2 w_ms / (w_ms^2 - w^2) (ns) of the bare Duffing
    transmon of `qubit` in level s at drive frequency f (GHz). `xp` jax.numpy keeps it
    differentiable in f; with numpy it returns a float."""
    q = device.qubit(qubit)
    n = np.arange(q.transmon.levels)
    energies = q.transmon.omega * n + 0.5 * q.transmon.delta * n * (n - 1)
    w = TWO_PI * frequency
    total = 0.0
    for m, element2 in ((level + 1, level + 1.0), (level - 1, float(level))):
        if 0 <= m < q.transmon.levels:
            w_ms = energies[m] - energies[level]
            total = total + element2 * 2.0 * w_ms / (w_ms**2 - w**2)
    return float(total) if xp is np else total
