"""The effective models of the sideband stages (`design`): a chain of levels |0> - c_0 - |1> - ...
whose last state is the one-photon state |g,1> that decays at kappa_r into |g,0>, solved as a
small Lindblad problem, and the couplings that empty it fastest within a flat top; for a robust
calibration (`ensemble`), the same with each member chip's detunings, couplings and linewidth,
and the couplings that minimise the ensemble-mean residual. Units: rad/ns, 1/ns, ns, GHz for the
transition shifts."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import minimize

from ..conventions import TWO_PI

__all__ = ["chain_residual", "lambda_couplings", "swap_coupling", "ChainMember", "member_residuals",
           "robust_couplings"]


def _chain_liouvillian(couplings: list[float], decay: float, dephasing: float, energies=None) -> np.ndarray:
    """Liouvillian (column-stacked rho) of a chain |0> - c_0 - |1> - ... - |n> whose last
    state decays at `decay` into an extra sink state and dephases at `dephasing` (the
    resonator's (gamma/2) D[n] on a one-photon state); `energies` (rad/ns, default 0) are the
    chain states' energies in the frame of the tones (their detunings, `chain_energies`).
    Dimension n + 2 (sink last)."""
    n = len(couplings) + 2
    h = np.zeros((n, n))
    for k, c in enumerate(couplings):
        h[k, k + 1] = h[k + 1, k] = c
    if energies is not None:
        h[np.arange(n - 1), np.arange(n - 1)] = energies
    last, sink = n - 2, n - 1
    jumps = [np.sqrt(decay) * np.outer(np.eye(n)[sink], np.eye(n)[last]),
             np.sqrt(dephasing) * np.outer(np.eye(n)[last], np.eye(n)[last])]
    eye = np.eye(n)
    lv = -1j * (np.kron(eye, h) - np.kron(h.T, eye))
    for j in jumps:
        jd = j.conj().T @ j
        lv += np.kron(j.conj(), j) - 0.5 * (np.kron(eye, jd) + np.kron(jd.T, eye))
    return lv


def chain_residual(couplings: list[float], decay: float, dephasing: float, duration: float, start: int = 0,
                   energies=None) -> float:
    """Population not in the sink after `duration` ns, starting in chain state `start` (0: the
    first); `energies`: the chain states' detunings (rad/ns, `_chain_liouvillian`)."""
    lv = _chain_liouvillian(couplings, decay, dephasing, energies)
    n = len(couplings) + 2
    rho0 = np.zeros((n, n))
    rho0[start, start] = 1.0
    rho = (expm(lv * duration) @ rho0.reshape(-1, order="F")).reshape(n, n, order="F")
    return float(1.0 - rho[-1, -1].real)


def lambda_couplings(kappa: float, duration: float, g_max: float, gamma: float = 0.0, starts=None,
                     xatol: float = 1e-7) -> tuple[float, float, float]:
    """(c1, g~, residual) minimising the population left in the Lambda chain e0 - f0 - g1
    after `duration` ns from |e,0>, with g~ <= g_max (rad/ns); g1 decays at kappa into g0
    and dephases with the resonator's gamma/2. starts: (c1, g~) starting points (default four
    spread over the couplings that matter); xatol: their tolerance (rad/ns)."""
    def cost(p):
        c1, g = np.abs(p)
        return float(np.log(chain_residual([c1, min(g, g_max)], kappa, 0.5 * gamma, duration) + 1e-300))

    if starts is None:
        starts = [(0.3 * kappa, 0.4 * kappa), (0.15 * kappa, 0.3 * kappa), (0.5 * kappa, 0.6 * kappa),
                  (0.3 * kappa, 1.0 * kappa)]
    best = min((minimize(cost, s, method="Nelder-Mead", options={"xatol": xatol, "fatol": 1e-9}) for s in starts),
               key=lambda r: r.fun)
    c1, g = np.abs(best.x)
    return float(c1), float(min(g, g_max)), float(math.exp(best.fun))


def swap_coupling(kappa: float, duration: float, g_max: float, gamma: float = 0.0,
                  photons: int = 1) -> tuple[float, float]:
    """(g~, residual): the sideband coupling of |f,n-1> <-> |g,n> (resonator state with
    `photons` = n, decaying at n kappa, dephasing at n^2 gamma/2) that empties |f,n-1>
    fastest within `duration`; g~ here is the coupling of the n-photon pair."""
    def cost(p):
        g = min(abs(p[0]), g_max)
        return float(np.log(chain_residual([g], photons * kappa, 0.5 * gamma * photons**2, duration) + 1e-300))

    best = min((minimize(cost, [f * kappa], method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10})
                for f in (0.25, 0.5, 1.0)), key=lambda r: r.fun)
    return float(min(abs(best.x[0]), g_max)), float(math.exp(best.fun))


@dataclass(frozen=True)
class ChainMember:
    """One chip of a robust calibration's ensemble as the chain sees it: the factor on the tones'
    amplitudes (`gain`), the shifts (GHz) of the e-f and f0-g1 transitions from the nominal
    chip's, and its kappa_r (1/ns)."""

    label: str
    gain: float
    ef_shift: float
    swap_shift: float
    kappa: float

    def energies(self, couplings: list[float], stark: tuple[float, ...]) -> list[float]:
        """Detunings (rad/ns) of the chain states e0, f0, g1 (Stage III, two couplings) or f0, g1
        (Stage II, one) from tones placed for the nominal chip: each transition's shift plus the
        change of its AC Stark shift, which grows with the swap coupling squared (`stark`: GHz per
        (rad/ns)^2 of the swap coupling, (ef, swap)) and with the amplitude factor squared."""
        grow = (self.gain ** 2 - 1.0) * couplings[-1] ** 2
        d_swap = TWO_PI * (self.swap_shift + stark[-1] * grow)
        if len(couplings) == 1:
            return [0.0, -d_swap]
        d_ef = TWO_PI * (self.ef_shift + stark[0] * grow)
        return [0.0, d_ef, d_ef - d_swap]

    def residual(self, couplings: list[float], stark: tuple[float, ...], dephasing: float, duration: float) -> float:
        """The chain's residual on this chip (`chain_residual`), the couplings scaled by `gain`."""
        return chain_residual([self.gain * c for c in couplings], self.kappa, dephasing, duration,
                              energies=self.energies(couplings, stark))


def member_residuals(members: list[ChainMember], couplings: list[float], stark: tuple[float, ...],
                     dephasing: float, duration: float) -> list[float]:
    """Each member's residual with the tones designed for `couplings` (rad/ns)."""
    return [m.residual(couplings, stark, dephasing, duration) for m in members]


def robust_couplings(members: list[ChainMember], start: list[float], g_max: float, stark: tuple[float, ...],
                     dephasing: float, duration: float) -> tuple[list[float], float]:
    """(couplings, ensemble-mean residual): the couplings (the swap's at most g_max) whose mean
    residual over the members is least, Nelder-Mead on its logarithm from `start` (the nominal
    optimum) and from 0.7 and 1.3 times it."""
    def capped(p):
        out = [abs(v) for v in p]
        out[-1] = min(out[-1], g_max)
        return out

    def cost(p):
        return math.log(float(np.mean(member_residuals(members, capped(p), stark, dephasing, duration))) + 1e-300)

    best = min((minimize(cost, [f * v for v in start], method="Nelder-Mead",
                         options={"xatol": 1e-7, "fatol": 1e-10}) for f in (1.0, 0.7, 1.3)), key=lambda r: r.fun)
    return capped(best.x), math.exp(best.fun)
