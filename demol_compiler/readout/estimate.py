"""Linear-response estimate of the optimal-filter readout SNR, with dephasing noise.

A cheap, differentiable stand-in for the SME checker (docs/readout.md, "SNR estimate"),
meant as the readout term of an optimiser's cost, not as a reported number.

Model. With the transmon frozen in a state s, the resonator is a linear oscillator at its
dressed frequency w_s, with decay kappa D[a] and the Table-1 dephasing (gamma/2) D[a^dag a].
Its Glauber P function stays a mixture of coherent states whose amplitude obeys, in the frame
of the bare resonator frequency (the SME's demodulation frame), the Ito equation

    d alpha = [-(i D_s + kappa/2 + gamma/4) alpha - i eps(t)] dt + i sqrt(gamma/2) alpha dW,

D_s = w_s - w_r, eps = c*/2 e^{-i (w - w_r) t} for a resonator tone Re[c e^{i w t}]. The
moments A = E alpha, n = E|alpha|^2 and M = E alpha^2 obey closed linear equations, and for
t >= t' E[alpha(t) | past] is linear in alpha(t'), so the covariances that the integrated
heterodyne signal S = Re int w* dJ needs are exact:

    Cov(alpha(t), alpha(t')*) = G(t, t') (n - |A|^2)(t'),  Cov(alpha(t), alpha(t')) = G(t, t') (M - A^2)(t'),
    G(t, t') = exp(-int_t'^t (i D_s + kappa/2 + gamma/4)).

The weights are the SME checker's, w = sqrt(eta kappa) (A_e - A_g) (trajectory means), and
Var S = int |w|^2/2 dt (white heterodyne noise) + eta kappa Var(Re int w* alpha dt) (pointer
fluctuations). The state with the transmon in e is a *branch mixture*: each branch is a
fixed sequence of transmon levels (e.g. e throughout, or e then f after the shelving pulse)
with a probability; means and variances of S are mixed by the law of total variance.

Not in the model: qubit transitions during the window (other than through branch weights),
photon-number-dependent (Kerr) shifts and drives on the transmon line; the SME includes them.
Units: ns, rad/ns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Branch", "pointer_moments", "signal_statistics", "snr_estimate", "estimate_schedule_snr"]


@dataclass(frozen=True)
class Branch:
    """One transmon history of a readout: its probability and its detuning D_s(t) (rad/ns,
    dressed resonator frequency minus bare, on the time grid)."""

    probability: float
    detuning: np.ndarray


def pointer_moments(eps, detuning, dt: float, kappa: float, gamma: float):
    """(A, n, M) at the grid midpoints for drive eps (complex, rad/ns) and detuning (rad/ns),
    both sampled on the midpoints of a grid of step dt (ns); RK4 per step. jax-traceable."""
    import jax
    import jax.numpy as jnp

    def rhs(y, e, lam1, lam2):
        a, n, m = y
        return (-lam1 * a - 1j * e, -kappa * n + 2.0 * jnp.imag(e * jnp.conj(a)), -lam2 * m - 2j * e * a)

    def step(y, x):
        e, d = x
        lam1 = 1j * d + 0.5 * kappa + 0.25 * gamma
        lam2 = 2j * d + kappa + gamma
        k1 = rhs(y, e, lam1, lam2)
        k2 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(y, k1)), e, lam1, lam2)
        k3 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(y, k2)), e, lam1, lam2)
        k4 = rhs(tuple(a + dt * b for a, b in zip(y, k3)), e, lam1, lam2)
        new = tuple(a + dt / 6.0 * (b + 2 * c + 2 * d_ + f) for a, b, c, d_, f in zip(y, k1, k2, k3, k4))
        mid = tuple(0.5 * (a + b) for a, b in zip(y, new))
        return new, mid

    y0 = (jnp.complex128(0.0), jnp.float64(0.0), jnp.complex128(0.0))
    _, (a, n, m) = jax.lax.scan(step, y0, (jnp.asarray(eps, dtype=jnp.complex128), jnp.asarray(detuning, dtype=jnp.float64)))
    return a, n, m


def signal_statistics(w, moments, detuning, dt: float, kappa: float, gamma: float, eta: float):
    """(mean, variance) of S = Re sum_k w_k* J_k for one branch; w (complex, per grid step)
    multiplies the record increments J_k = sqrt(eta kappa) alpha_k dt + dZ_k."""
    import jax.numpy as jnp

    a, n, m = moments
    lam = 1j * jnp.asarray(detuning) + 0.5 * kappa + 0.25 * gamma
    cum = jnp.concatenate([jnp.zeros(1, dtype=jnp.complex128), jnp.cumsum(lam * dt)])[:-1]
    later = jnp.arange(a.shape[0])[:, None] >= jnp.arange(a.shape[0])[None, :]
    prop = jnp.where(later, jnp.exp(-(cum[:, None] - cum[None, :]) * later), 0.0)  # G(t_j, t_k), j >= k
    v = n - jnp.abs(a) ** 2
    u = m - a**2
    c = prop * v[None, :]
    c = c + jnp.conj(c.T) - jnp.diag(jnp.diag(c))
    ct = prop * u[None, :]
    ct = ct + ct.T - jnp.diag(jnp.diag(ct))
    wc = jnp.conj(w)
    field = 0.5 * jnp.real(wc @ c @ jnp.conj(wc) + wc @ ct @ wc) * eta * kappa * dt * dt
    white = 0.5 * jnp.sum(jnp.abs(w) ** 2) * dt
    mean = jnp.sqrt(eta * kappa) * dt * jnp.sum(jnp.real(wc * a))
    return mean, field + white, white


def snr_estimate(eps, branches_g, branches_e, dt: float, kappa: float, gamma: float, eta: float = 1.0, eps_e=None):
    """SNR = |<S_e> - <S_g>| / ((sigma_g + sigma_e)/2) with the SME checker's weights, for
    resonator drive eps on the grid midpoints and lists of Branch for each prepared state.
    `eps_e`, if given, is the drive the resonator sees with the transmon prepared in e (a
    qubit-state-dependent drive, e.g. transmon-mediated); default eps for both.
    Returns a dict of jax scalars: snr, white_fraction (white noise share of Var S, mean of
    the two states). jax-differentiable in eps."""
    import jax.numpy as jnp

    def mixture(branches, drive):
        return [(b.probability, b.detuning, pointer_moments(drive, b.detuning, dt, kappa, gamma)) for b in branches]

    mix = {"g": mixture(branches_g, eps), "e": mixture(branches_e, eps if eps_e is None else eps_e)}
    mean_a = {s: sum(p * mom[0] for p, _, mom in mix[s]) / sum(p for p, _, _ in mix[s]) for s in mix}
    w = jnp.sqrt(eta * kappa) * (mean_a["e"] - mean_a["g"])
    stats = {}
    for s, items in mix.items():
        total = sum(p for p, _, _ in items)
        parts = [(p / total, signal_statistics(w, mom, d, dt, kappa, gamma, eta)) for p, d, mom in items]
        mean = sum(p * st[0] for p, st in parts)
        second = sum(p * (st[1] + st[0] ** 2) for p, st in parts)
        white = sum(p * st[2] for p, st in parts)
        stats[s] = (mean, second - mean**2, white)
    sigma = 0.5 * (jnp.sqrt(stats["g"][1]) + jnp.sqrt(stats["e"][1]))
    snr = jnp.abs(stats["e"][0] - stats["g"][0]) / sigma
    white_fraction = 0.5 * (stats["g"][2] / stats["g"][1] + stats["e"][2] / stats["e"][1])
    final_photons = {s: max(mom[1][-1] for _, _, mom in items) for s, items in mix.items()}
    peak_photons = {s: max(jnp.max(mom[1]) for _, _, mom in items) for s, items in mix.items()}
    return {"snr": snr, "white_fraction": white_fraction, "final_photons_g": final_photons["g"],
            "final_photons_e": final_photons["e"], "peak_photons": jnp.maximum(peak_photons["g"], peak_photons["e"])}


def _resonator_drive(schedule, stage: str, dt: float):
    """(t_mid, eps, block) of the resonator line's tones over the stage block: eps = b*/2 with
    b the complex baseband of the tones taken at the bare w_r (block-local time)."""
    from ..pulses.tones import baseband_from_packed, pack_pulses

    block = next(b for b in schedule.timed.blocks if b.name == stage)
    line = schedule.line_for("resonator").name
    w_r = schedule.device.qubit(schedule.timed.qubit).resonator.omega
    n = int(round(block.duration / dt))
    tau = (np.arange(n) + 0.5) * dt
    packed = pack_pulses((0.0, block.duration, p) for p in block.pulses if p.line == line)
    return tau, 0.5 * np.conj(baseband_from_packed(tau, packed, w_r)), block


def estimate_schedule_snr(schedule, *, stage: str = "readout_reset", eta: float = 1.0, dt: float = 0.25,
                          shelved_fraction: float | None = None) -> dict:
    """SNR estimate of a compiled schedule's readout window (see module docstring).

    The prepared e state is one branch (e throughout) or, when the block has a `shelve_ef`
    tone, two: shelved to f at the middle of that tone with probability `shelved_fraction`
    (default 1), and left in e. Dressed frequencies from the spec's truncation."""
    import jax

    from ..conventions import TWO_PI
    from ..physics.spectrum import transitions

    jax.config.update("jax_enable_x64", True)
    tau, eps, block = _resonator_drive(schedule, stage, dt)
    xy = schedule.line_for("transmon").name
    other = [p.label for p in block.pulses if p.line == xy and p.label != "shelve_ef"]
    if other:
        raise ValueError(f"estimate_schedule_snr: transmon-line tones {other} drive the resonator through the "
                         "coupling, which this model does not include; use the SME checker (run_readout)")
    dev = schedule.device
    q = dev.qubit(schedule.timed.qubit)
    tr = transitions(dev, schedule.timed.qubit)
    w_r = q.resonator.omega

    def det(f):
        return np.full(tau.shape, TWO_PI * f - w_r)

    shelve = [p for p in block.pulses if p.label == "shelve_ef"]
    branches_e = [Branch(1.0, det(tr.resonator_e))]
    if shelve:
        p_f = 1.0 if shelved_fraction is None else float(shelved_fraction)
        t_switch = 0.5 * (shelve[0].envelope.t0 + shelve[0].envelope.t1)
        switched = np.where(tau < t_switch, TWO_PI * tr.resonator_e - w_r, TWO_PI * tr.resonator_f - w_r)
        branches_e = [Branch(p_f, switched), Branch(1.0 - p_f, det(tr.resonator_e))]
        branches_e = [b for b in branches_e if b.probability > 0.0]
    out = snr_estimate(eps, [Branch(1.0, det(tr.resonator_g))], branches_e, dt, q.resonator.kappa,
                       q.resonator.gamma, eta)
    return {k: float(v) for k, v in out.items()}
