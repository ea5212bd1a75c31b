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

Transmon-line tones near the resonator (the conditional-displacement readout) enter through
the transmon's linear polarisability x_s (physics/polarisability.py): in level s a tone
E cos(w t) gives <X_q> = -x_s(w) E cos(w t), hence the resonator drive -g x_s E cos(w t), so
every branch carries its own drive. Qubit transitions during the window are branches too:
each prepared level makes at most one transition, down or up, at the rate out of its
dressed state with the branch's own photon number (`dressed_transition_rates`: with
bare-operator dissipators the photon admixture of |f,0> makes it decay 9x faster than its
bare T1, and photons excite g -> e and f -> level 3), at a time in one of `decay_bins`
intervals.

Through a Purcell filter (readout line on the filter, record sqrt(eta kappa_f) a_f, as the
SME monitors it) the pointer is the coupled pair alpha = (alpha_r, alpha_f), still a mixture
of coherent states, in the same frame:

    d alpha = [-L_s alpha - i e(t)] dt + B alpha dW,   B = diag(i sqrt(gamma/2), 0),
    L_s = [[i D_s + kappa/2 + gamma/4, i J], [i J, i D_f + kappa_f/2]],   D_f = w_f - w_r,

e = (resonator drive, filter drive): the transmon-mediated drive on the resonator, the
readout line's on the filter. A = E alpha, N = E alpha alpha^dag and M = E alpha alpha^T
obey dA = -L A - i e, dN = -L N - N L^dag - i (e A^dag - A e^dag) + B N B^dag and dM = -L M
- M L^T - i (e A^T + A e^T) + B M B^T (`coupled_moments`); the two-time covariances are G(t,
t') (N - A A^dag)(t') and G(t, t') (M - A A^T)(t') with G the propagator of -L, summed
against the weights by a backward recursion (`coupled_signal_statistics`). The weights are
sqrt(eta kappa_f) (A_f,e - A_f,g), the mean sqrt(eta kappa_f) Re int w* A_f; kappa (the
resonator's internal loss) is unmonitored. Photon numbers and the reset figure are the
resonator's, N_rr. Without a filter the one-mode formulas above are used unchanged.

Not in the model: a second transition (e.g. level 3 back to f), photon-number-dependent
(Kerr) shifts and the transmon's nonlinear response to strong tones; the SME includes them.
Units: ns, rad/ns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.polarisability import polarisability

def _jnp():
    from ..jax64 import jnp

    return jnp


__all__ = ["Branch", "pointer_moments", "signal_statistics", "coupled_moments", "coupled_signal_statistics",
           "FilterLink", "snr_estimate", "dressed_transition_rates",
           "transition_branches", "ESTIMATE_LEVELS", "midpoint_grid", "resonator_frame_drive", "shelve_time", "ReadoutPhysics", "readout_branches", "estimate_pulses_snr", "estimate_schedule_snr"]


@dataclass(frozen=True)
class Branch:
    """One transmon history of a readout: its probability, its detuning D_s(t) (rad/ns,
    dressed resonator frequency minus bare, on the time grid) and, if the resonator's drive
    depends on the transmon level, the drive it sees (complex rad/ns; None: the common one).
    With a filter (`snr_estimate(filter=...)`): `drive` is the resonator's own drive (None:
    none) and `filter_drive` the filter's (None: the common one)."""

    probability: float
    detuning: np.ndarray
    drive: object = None
    filter_drive: object = None


@dataclass(frozen=True)
class FilterLink:
    """The Purcell filter as the estimate sees it (rad/ns): decay kappa_f, coupling J and
    detuning D_f = w_f - w_r from the bare resonator frequency (the estimate's frame)."""

    kappa: float
    j: float
    detuning: float


def pointer_moments(eps, detuning, dt: float, kappa: float, gamma: float):
    """(A, n, M) at the grid midpoints for drive eps (complex, rad/ns) and detuning (rad/ns),
    both sampled on the midpoints of a grid of step dt (ns); RK4 per step. jax-traceable."""
    from ..jax64 import jax, jnp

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
    from ..jax64 import jnp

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


def _coupling_matrix(jnp, d, kappa, gamma, link):
    """L_s of the module docstring for resonator detuning d (rad/ns)."""
    return jnp.array([[1j * d + 0.5 * kappa + 0.25 * gamma, 1j * link.j],
                      [1j * link.j, 1j * link.detuning + 0.5 * link.kappa]], dtype=jnp.complex128)


def coupled_moments(drive_r, drive_f, detuning, dt: float, kappa: float, gamma: float, link: FilterLink):
    """(A (K, 2), N (K, 2, 2), M (K, 2, 2)) of the resonator-filter pair (index 0 resonator,
    1 filter) at the grid midpoints, for drives (complex rad/ns) and resonator detuning
    (rad/ns) on the midpoints of a grid of step dt (ns); RK4 per step. jax-traceable."""
    from ..jax64 import jax, jnp

    proj = jnp.array([[1.0, 0.0], [0.0, 0.0]], dtype=jnp.complex128)

    def rhs(y, e, lmat):
        a, n, m = y
        ea = jnp.outer(e, jnp.conj(a))
        dn = -lmat @ n - n @ jnp.conj(lmat.T) - 1j * (ea - jnp.conj(ea.T)) + 0.5 * gamma * proj @ n @ proj
        em = jnp.outer(e, a)
        dm = -lmat @ m - m @ lmat.T - 1j * (em + em.T) - 0.5 * gamma * proj @ m @ proj
        return (-lmat @ a - 1j * e, dn, dm)

    def step(y, x):
        er, ef, d = x
        e = jnp.stack([er, ef])
        lmat = _coupling_matrix(jnp, d, kappa, gamma, link)
        k1 = rhs(y, e, lmat)
        k2 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(y, k1)), e, lmat)
        k3 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(y, k2)), e, lmat)
        k4 = rhs(tuple(a + dt * b for a, b in zip(y, k3)), e, lmat)
        new = tuple(a + dt / 6.0 * (b + 2 * c + 2 * d_ + f) for a, b, c, d_, f in zip(y, k1, k2, k3, k4))
        mid = tuple(0.5 * (a + b) for a, b in zip(y, new))
        return new, mid

    y0 = (jnp.zeros(2, dtype=jnp.complex128), jnp.zeros((2, 2), dtype=jnp.complex128),
          jnp.zeros((2, 2), dtype=jnp.complex128))
    xs = (jnp.asarray(drive_r, dtype=jnp.complex128), jnp.asarray(drive_f, dtype=jnp.complex128),
          jnp.asarray(detuning, dtype=jnp.float64))
    _, (a, n, m) = jax.lax.scan(step, y0, xs)
    return a, n, m


def coupled_signal_statistics(w, moments, detuning, dt: float, kappa: float, gamma: float, link: FilterLink,
                              eta: float):
    """(mean, variance, white part) of S = Re sum_k w_k* J_k for one branch of the pair, with
    J_k = sqrt(eta kappa_f) alpha_f,k dt + dZ_k the filter's record increments. The pointer
    part sum_jk c_j c_k* Cov(alpha_f,j, alpha_f,k*) (and its unconjugated twin), c = w* dt,
    takes h_k = sum_{j >= k} c_j e_f^T G(t_j, t_k) by a backward recursion (G over one step:
    the RK4 polynomial of -L dt), so no propagator is ever inverted."""
    from ..jax64 import jax, jnp

    a, n, m = moments
    c = jnp.conj(w) * dt
    cov = n - a[:, :, None] * jnp.conj(a)[:, None, :]  # N - A A^dag
    twin = m - a[:, :, None] * a[:, None, :]  # M - A A^T
    eye = jnp.eye(2, dtype=jnp.complex128)
    e_f = jnp.array([0.0, 1.0], dtype=jnp.complex128)

    def propagator(d):
        x = -_coupling_matrix(jnp, d, kappa, gamma, link) * dt
        x2 = x @ x
        return eye + x + x2 / 2.0 + x2 @ x / 6.0 + x2 @ x2 / 24.0

    def back(h_next, inputs):
        ck, d = inputs
        h = ck * e_f + h_next @ propagator(d)
        return h, h

    # h_K = c_K e_f, h_k = c_k e_f + h_{k+1} Phi_k (Phi_k from midpoint k to k + 1)
    _, hs = jax.lax.scan(back, jnp.zeros(2, dtype=jnp.complex128), (c, jnp.asarray(detuning, dtype=jnp.float64)),
                         reverse=True)
    upper = jnp.sum(jnp.conj(c) * jnp.einsum("ki,kij->kj", hs, cov)[:, 1])  # sum_{j >= k} c_j c_k* K_jk
    upper_t = jnp.sum(c * jnp.einsum("ki,kij->kj", hs, twin)[:, 1])  # sum_{j >= k} c_j c_k K'_jk
    full = 2.0 * jnp.real(upper) - jnp.sum(jnp.abs(c) ** 2 * jnp.real(cov[:, 1, 1]))
    full_t = 2.0 * upper_t - jnp.sum(c**2 * twin[:, 1, 1])
    field = 0.5 * (full + jnp.real(full_t)) * eta * link.kappa
    white = 0.5 * jnp.sum(jnp.abs(w) ** 2) * dt
    mean = jnp.sqrt(eta * link.kappa) * dt * jnp.sum(jnp.real(jnp.conj(w) * a[:, 1]))
    return mean, field + white, white


def snr_estimate(eps, branches_g, branches_e, dt: float, kappa: float, gamma: float, eta: float = 1.0, eps_e=None,
                 filter: FilterLink | None = None):
    """SNR = |<S_e> - <S_g>| / ((sigma_g + sigma_e)/2) with the SME checker's weights, for
    resonator drive eps on the grid midpoints and lists of Branch for each prepared state.
    `eps_e`, if given, is the drive the resonator sees with the transmon prepared in e (a
    qubit-state-dependent drive, e.g. transmon-mediated); default eps for both.
    `filter` (a FilterLink): the record is the filter's output, eps (and eps_e) the filter's
    common drive, each Branch.drive the resonator's own (module docstring).
    Returns a dict of jax scalars: snr, white_fraction (white noise share of Var S, mean of
    the two states), photon numbers at the end (largest branch: final_photons_s; branch
    mean: mean_final_photons_s) and the peak over branches and time. jax-differentiable in eps."""
    from ..jax64 import jax, jnp

    if filter is None:
        moments = jax.vmap(pointer_moments, in_axes=(0, 0, None, None, None))
        statistics = jax.vmap(signal_statistics, in_axes=(None, 0, 0, None, None, None, None))
        record = kappa
    else:
        moments = jax.vmap(coupled_moments, in_axes=(0, 0, 0, None, None, None, None))
        statistics = jax.vmap(coupled_signal_statistics, in_axes=(None, 0, 0, None, None, None, None, None))
        record = filter.kappa

    def mixture(branches, drive):
        """(normalised probabilities (B,), detunings (B, N), moments (A, n, M) each (B, N)):
        all branches of a state in one batch (one trace, whatever their number)."""
        p = jnp.stack([jnp.asarray(b.probability, dtype=jnp.float64) for b in branches])
        det = jnp.stack([jnp.asarray(b.detuning, dtype=jnp.float64) for b in branches])
        if filter is None:
            drv = jnp.stack([jnp.asarray(drive if b.drive is None else b.drive, dtype=jnp.complex128)
                             for b in branches])
            return p / jnp.sum(p), det, moments(drv, det, dt, kappa, gamma)
        drive = jnp.asarray(drive, dtype=jnp.complex128)
        drv_r = jnp.stack([jnp.zeros_like(drive) if b.drive is None else jnp.asarray(b.drive, dtype=jnp.complex128)
                           for b in branches])
        drv_f = jnp.stack([drive if b.filter_drive is None else jnp.asarray(b.filter_drive, dtype=jnp.complex128)
                           for b in branches])
        return p / jnp.sum(p), det, moments(drv_r, drv_f, det, dt, kappa, gamma, filter)

    def field(mom):
        """The monitored mode's mean (B, N) and the resonator's photon number (B, N)."""
        if filter is None:
            return mom[0], mom[1]
        return mom[0][..., 1], jnp.real(mom[1][..., 0, 0])

    mix = {"g": mixture(branches_g, eps), "e": mixture(branches_e, eps if eps_e is None else eps_e)}
    mean_a = {s: jnp.tensordot(p, field(mom)[0], axes=1) for s, (p, _, mom) in mix.items()}
    w = jnp.sqrt(eta * record) * (mean_a["e"] - mean_a["g"])
    stats = {}
    for s, (p, det, mom) in mix.items():
        if filter is None:
            mean_b, var_b, white_b = statistics(w, mom, det, dt, kappa, gamma, eta)
        else:
            mean_b, var_b, white_b = statistics(w, mom, det, dt, kappa, gamma, filter, eta)
        mean = jnp.sum(p * mean_b)
        stats[s] = (mean, jnp.sum(p * (var_b + mean_b**2)) - mean**2, jnp.sum(p * white_b))
    sigma = 0.5 * (jnp.sqrt(stats["g"][1]) + jnp.sqrt(stats["e"][1]))
    snr = jnp.abs(stats["e"][0] - stats["g"][0]) / sigma
    white_fraction = 0.5 * (stats["g"][2] / stats["g"][1] + stats["e"][2] / stats["e"][1])
    photons = {s: field(mom)[1] for s, (_, _, mom) in mix.items()}
    return {"snr": snr, "white_fraction": white_fraction,
            "final_photons_g": jnp.max(photons["g"][:, -1]), "final_photons_e": jnp.max(photons["e"][:, -1]),
            "mean_final_photons_g": jnp.sum(mix["g"][0] * photons["g"][:, -1]),
            "mean_final_photons_e": jnp.sum(mix["e"][0] * photons["e"][:, -1]),
            "peak_photons": jnp.maximum(jnp.max(photons["g"]), jnp.max(photons["e"]))}


def dressed_transition_rates(device, qubit: str, levels: tuple[int, int] | None = None, photons: int = 1,
                             spec=None):
    """(down, up): arrays of shape (N_q, 2) with the rate (1/ns) out of dressed |s, n> into
    the dressed states of transmon level s - 1 (down) and s + 1 (up), any photon number, as
    a + b n: sum over the collapse operators L of Eq. (3) of |<m|L|s,n>|^2, evaluated at
    n = 0 and n = `photons`. The bare-operator dissipators act on the photon admixture of the
    dressed states ("dressed dephasing"): on the paper device |f,0> decays to e at 2.1e-3 /ns
    (9x its bare T1 rate) and every photon adds 0.85e-3 /ns, and each photon excites g -> e at
    3.1e-4 /ns and f -> level 3 at 1.8e-3 /ns. Linear in n to a few % up to 3 photons.
    With a Purcell filter, the transmon-resonator pair's rates (its low-frequency resonator
    dephasing drives none). `spec`: the DressedSpectrum at `levels`, if the caller has it."""
    from ..physics.spectrum import dressed_spectrum
    from ..physics.operators import build_model, collapse_operators

    spec = spec or dressed_spectrum(device, qubit, levels)
    # the spectrum is the transmon-resonator pair's (a filter is left out of it): the pair's
    # own collapse operators (the filter's Purcell part at the transmon's frequencies is
    # below 1e-7 /ns on paper_purcell, `physics.linewidths`)
    ops = collapse_operators(build_model(device, qubit, (*spec.levels, 1)))
    level_of = np.array([lab[0] for lab in spec.labels])
    nq = spec.levels[0]

    def rate(s_level, n, target):
        if not 0 <= target < nq:
            return 0.0
        v = spec.vectors[:, spec.index(s_level, n)]
        into = spec.vectors[:, level_of == target]
        return sum(float(np.sum(np.abs(into.conj().T @ (op @ v)) ** 2)) for op in ops)

    out = []
    for step in (-1, 1):
        table = np.zeros((nq, 2))
        for s_level in range(nq):
            r0, r1 = rate(s_level, 0, s_level + step), rate(s_level, photons, s_level + step)
            table[s_level] = (r0, (r1 - r0) / photons)
        out.append(table)
    return out[0], out[1]


def transition_branches(phys, tau, levels_before: int, parent: int, t_switch: float, bins: int, drive,
                        probability: float = 1.0, filter_drive=None):
    """Branches of a prepared state whose transmon level is `levels_before` until t_switch
    (ns) and `parent` after, with one transition (to parent - 1 or parent + 1, at the dressed
    rates a + b n(t) of `phys`, n(t) the parent branch's own mean photon number) at a time in
    one of `bins` equal intervals of [t_switch, T] (the switch at each interval's middle), or
    none. `drive[s]` is the resonator drive with the transmon in level s on the uniform grid
    `tau` of midpoints (numpy or jax); `filter_drive` the filter's (with a filter: `phys.link`).
    Returns the parent branch first."""
    xp = np if isinstance(drive, np.ndarray) else _jnp()
    tau = np.asarray(tau)
    dt = float(tau[1] - tau[0])
    idx = np.arange(tau.shape[0])
    det = np.asarray(phys.detuning)

    def branch(p, lv):
        return Branch(p, det[lv], drive[lv, idx], filter_drive)

    base = np.where(tau < t_switch, levels_before, parent)
    channels = [(lv, r) for lv, r in ((parent - 1, phys.down[parent]), (parent + 1, phys.up[parent]))
                if 0 <= lv < len(det) and (r[0] > 0 or r[1] > 0)]
    if bins <= 0 or not channels:
        return [branch(probability, base)]
    if phys.link is None:
        _, n, _ = pointer_moments(drive[base, idx], det[base], dt, phys.kappa, phys.gamma)
    else:
        _, nn, _ = coupled_moments(drive[base, idx], filter_drive, det[base], dt, phys.kappa, phys.gamma, phys.link)
        n = xp.real(nn[:, 0, 0])
    after = (tau >= t_switch).astype(float)
    rates = [after * (r[0] + r[1] * n) for _, r in channels]
    total = sum(rates)
    survive = xp.exp(-xp.cumsum(total) * dt)  # at the end of each step
    edges = np.linspace(t_switch, float(tau[-1]) + 0.5 * dt, bins + 1)
    k_edges = np.searchsorted(tau, edges)  # steps whose midpoint lies in each interval
    out = [branch(probability * survive[-1], base)]
    for k in range(bins):
        lo, hi = int(k_edges[k]), int(k_edges[k + 1])
        if hi <= lo:
            continue
        jumped = (survive[lo - 1] if lo > 0 else 1.0) - survive[hi - 1]
        share = xp.sum(total[lo:hi])
        t_mid = 0.5 * (edges[k] + edges[k + 1])
        for (target, _), r in zip(channels, rates):
            lv = np.where(tau < t_switch, levels_before, np.where(tau < t_mid, parent, target))
            out.append(branch(probability * jumped * xp.sum(r[lo:hi]) / xp.maximum(share, 1e-300), lv))
    return out


def midpoint_grid(duration: float, dt: float) -> np.ndarray:
    """Midpoints (ns) of the estimate's time grid over [0, duration]."""
    return (np.arange(int(round(duration / dt))) + 0.5) * dt


def resonator_frame_drive(tau, packed, w_r: float, xp=np):
    """eps(t) = b*/2 (rad/ns) of packed tones, b their complex baseband at the bare w_r: the
    drive the moment equations take."""
    from ..pulses.tones import baseband_from_packed

    return 0.5 * xp.conj(baseband_from_packed(tau, packed, w_r, xp=xp))


def shelve_time(pulses) -> float | None:
    """Middle (ns) of the `shelve_ef` pulse, where the estimate moves e to f (None: none)."""
    shelve = [p for p in pulses if p.label == "shelve_ef"]
    return 0.5 * sum(shelve[0].envelope.support()) if shelve else None


def _tones(device, qubit: str, pulses, duration: float, dt: float):
    """(t_mid, drive eps of the readout line's tones on its mode, [(frequency GHz, eps) of
    each transmon-line tone other than the shelving pulse]) of a block of `pulses` lasting
    `duration` ns (block-local time)."""
    from ..pulses.tones import pack_pulses

    q = device.qubit(qubit)
    ro, xy = q.line_for("readout")[0], q.line_for("transmon")[0]
    tau = midpoint_grid(duration, dt)

    def drive(tones):
        return resonator_frame_drive(tau, pack_pulses((0.0, duration, p) for p in tones), q.resonator.omega)

    eps = drive([p for p in pulses if p.line == ro])
    transmon = [(p.frequency, drive([p])) for p in pulses if p.line == xy and p.label != "shelve_ef"]
    return tau, eps, transmon


#: Transmon levels the estimate follows: g, e, f and the level above f (reached by
#: measurement-induced excitation of the shelved state).
ESTIMATE_LEVELS = 4


@dataclass(frozen=True)
class ReadoutPhysics:
    """What the estimate needs of a device (rad/ns, 1/ns): bare w_r, resonator kappa (its
    internal loss, where a filter carries the signal) and gamma, coupling g, the dressed resonator detuning D_s for transmon levels s < 4, their
    transition rates down[s], up[s] = (a, b) for a + b n (`dressed_transition_rates`), and
    the polarisability (ns) of each level at a frequency (GHz); `link` the Purcell filter
    the readout line drives and the record comes from (None: the resonator's own)."""

    w_r: float
    kappa: float
    gamma: float
    g: float
    detuning: np.ndarray
    down: np.ndarray
    up: np.ndarray
    device: object
    qubit: str
    link: FilterLink | None = None  # the Purcell filter, where the readout line drives it

    @classmethod
    def of(cls, device, qubit: str) -> "ReadoutPhysics":
        from ..conventions import TWO_PI
        from ..physics.spectrum import dressed_spectrum

        q = device.qubit(qubit)
        spec = dressed_spectrum(device, qubit)
        top = min(ESTIMATE_LEVELS, spec.levels[0])
        det = np.array([TWO_PI * spec.frequency((s, 1), (s, 0)) - q.resonator.omega for s in range(top)])
        down, up = dressed_transition_rates(device, qubit, spec=spec)
        up = up[:top].copy()
        up[top - 1] = 0.0  # no level above the last one followed
        link = None
        if q.purcell_filter is not None:
            if q.readout_target != "filter":
                raise NotImplementedError("the SNR estimate of a filter device reads the filter's output: "
                                          "its readout line must target the filter")
            f = q.purcell_filter
            link = FilterLink(f.kappa, f.j, f.omega - q.resonator.omega)
        return cls(q.resonator.omega, q.resonator.kappa, q.resonator.gamma, q.g, det, down[:top], up, device, qubit,
                   link)

    @property
    def levels(self) -> int:
        return int(self.detuning.shape[0])

    def polarisability(self, level: int, frequency, xp=np):
        """x_s (ns) of `level` at `frequency` (GHz), `physics.polarisability`."""
        return polarisability(self.device, self.qubit, level, frequency, xp=xp)


def readout_branches(phys: ReadoutPhysics, tau, eps, transmon, shelve_time: float | None, *,
                     shelved_fraction: float = 1.0, decay_bins: int = 12):
    """(branches_g, branches_e) of a readout window on the grid `tau` (ns): resonator drive
    eps (complex, rad/ns), transmon-line tones `transmon` = [(frequency GHz, b*/2 of the tone
    at w_r)] (frequencies may be traced), shelving to f at `shelve_time` (None: no shelving)
    with `shelved_fraction`. Each prepared level makes at most one transition up or down, at
    the dressed rates with its own photon number, in `decay_bins` intervals (0: none). The
    drives may be jax arrays (the optimiser's cost traces through this). With a filter
    (`phys.link`) eps is the readout line's drive on the filter and each branch carries it as
    its filter_drive, the transmon tones as its resonator drive."""
    xp = np if isinstance(eps, np.ndarray) else _jnp()
    if phys.link is None:
        drive = xp.stack([eps - phys.g * sum(phys.polarisability(s, f, xp=xp) * b for f, b in transmon)
                          for s in range(phys.levels)])
        filter_drive = None
    else:  # the readout line drives the filter, the transmon tones the resonator
        drive = xp.stack([xp.zeros_like(eps) - phys.g * sum(phys.polarisability(s, f, xp=xp) * b for f, b in transmon)
                          for s in range(phys.levels)])
        filter_drive = eps
    kw = {"filter_drive": filter_drive}
    if shelve_time is not None:
        branches_e = transition_branches(phys, tau, 1, 2, shelve_time, decay_bins, drive, shelved_fraction, **kw)
        if shelved_fraction < 1.0:
            branches_e += transition_branches(phys, tau, 1, 1, 0.0, decay_bins, drive, 1.0 - shelved_fraction, **kw)
    else:
        branches_e = transition_branches(phys, tau, 1, 1, 0.0, decay_bins, drive, **kw)
    return transition_branches(phys, tau, 0, 0, 0.0, decay_bins, drive, **kw), branches_e


def estimate_pulses_snr(device, qubit: str, pulses, duration: float, *, eta: float = 1.0, dt: float = 0.25,
                        shelved_fraction: float = 1.0, decay_bins: int = 12, phys: ReadoutPhysics | None = None) -> dict:
    """SNR estimate of a readout window of `pulses` (PulseEvents, block-local times, ns) on
    `qubit` of `device` (see module docstring and `estimate_schedule_snr`). Returns floats."""
    from ..jax64 import jax

    jax.config.update("jax_enable_x64", True)
    tau, eps, transmon = _tones(device, qubit, pulses, duration, dt)
    phys = phys or ReadoutPhysics.of(device, qubit)
    bg, be = readout_branches(phys, tau, eps, transmon, shelve_time(pulses), decay_bins=decay_bins,
                              shelved_fraction=float(shelved_fraction))
    out = snr_estimate(eps, bg, be, dt, phys.kappa, phys.gamma, eta, filter=phys.link)
    return {k: float(v) for k, v in out.items()}


def estimate_schedule_snr(schedule, *, stage: str = "readout_reset", eta: float = 1.0, dt: float = 0.25,
                          shelved_fraction: float | None = None, decay_bins: int = 12) -> dict:
    """SNR estimate of a compiled schedule's readout window (see module docstring).

    The prepared e state is shelved to f at the middle of a `shelve_ef` tone with probability
    `shelved_fraction` (default 1), if the block has one; the bright level (f if shelved, else
    e) decays at its dressed rate (`decay_bins` 0: no decay). Transmon-line tones drive the
    resonator through the polarisability of each level. Dressed frequencies and rates from
    the spec's truncation. Returns floats: snr, white_fraction, photon numbers."""
    block = next(b for b in schedule.timed.blocks if b.name == stage)
    return estimate_pulses_snr(schedule.device, schedule.timed.qubit, block.pulses, block.duration, eta=eta, dt=dt,
                               shelved_fraction=1.0 if shelved_fraction is None else shelved_fraction,
                               decay_bins=decay_bins)
