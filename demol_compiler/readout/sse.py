"""Pure-state unravelling of the readout SME (Appendix A), batched over trajectories: the
integrator (jax; the fused CPU kernel is `sse_fused`). The problem it solves (measurement,
time grid, records, PRNG keys) is `sse_problem`.

Physics: the lab-frame model of `demol_compiler.physics.operators` (Eqs. 1-3, no RWA),
written in the interaction picture of the bare H0 like the Lindblad solver:
    H_I(t) = g X_q(t) X_r(t) + Omega_q(t) X_q(t) + Omega_r(t) X_r(t)   (+ optional static
             diagonal `extra_diag`, used only by the analytic tests),
    X_q(t) = sum_n sqrt(n) e^{-i w_n t} |n-1><n| + h.c.,  X_r(t) = a_r e^{-i w_r t} + h.c.
The state is a (N_q, N_r) array (flattened index n_q * N_r + n_r); X_q, X_r act as
phase-weighted shifts along one axis, so no matrix is ever formed.

Channels. The resonator decay kappa_r (1 + n_th,r) D[a_r] is split into the monitored
part eta kappa_r D[a_r] (measurement operator M = sqrt(kappa_r) a_r, efficiency eta) and
an unmonitored remainder (kappa_r (1 + n_th,r) - eta kappa_r) D[a_r]; both are unravelled
diffusively. Heterodyne (default): M is recorded through a complex Wiener increment dZ
(E|dZ|^2 = dt, E dZ^2 = 0), i.e. two quadratures each with efficiency eta/2. Homodyne:
the quadrature M e^{-i phi} + h.c. with a real increment. The record is demodulated at
the bare resonator frequency w_r: in this frame
    heterodyne  dJ = sqrt(eta kappa_r) <a_r> dt + dZ          (I = Re, Q = Im)
    homodyne    dY = sqrt(eta kappa_r) <a_r e^{-i phi} + h.c.> dt + dW
(the lab-frame phase e^{-i w_r t} of a_r(t) is absorbed exactly into the isotropic
complex noise, resp. into a homodyne local oscillator at w_r). Every other channel of
Eq. (3) (transmon decay, thermal excitation and dephasing, resonator thermal excitation
and dephasing) is unravelled by quantum jumps (waiting-time method: a jump fires when
the integrated total jump rate, trapezoid rule, exceeds an Exp(1) threshold; the jump
operator is chosen with probability proportional to <L_k^dag L_k>). Averaged over
trajectories, |psi><psi| obeys the Lindblad equation of the model, and conditioned on
the record alone it obeys the paper's SME; the record statistics do not depend on how
the unmonitored channels are unravelled.

Scheme per step h (t_n = t0 + n h, never accumulated):
  1. deterministic part psi' = RK4 step of d psi/dt = (-i H_I(t) - K/2) psi, K the
     (diagonal) sum of all L^dag L (drives read on the half-step grid);
  2. Milstein kick of the linear (unnormalised) SSE with the record increments:
     psi'' = psi' + dV a psi' + (dV^2 - s_hom^2 h)/2 a^2 psi', dV = sum_k s_k dJ_k^*
     (heterodyne) or s dY (homodyne); all noises multiply the same operator a_r, so the
     noise is commutative and this is the full Milstein scheme (no Levy areas);
  3. normalise (a Kraus-type map, so positivity and normalisation hold by construction,
     in the spirit of Rouchon & Ralph 2015); then the jump test.
Lie splitting of 1 and 2 leaves a local error [A, M] O(h^{3/2}) of zero mean, so the
diffusive part keeps strong order 1 (tested in tests/readout/test_readout_sse.py); the record
drift <a_r> h is the trapezoid of its values at the start of the step and after step 1
(the same increment enters the kick).

Filter and low-frequency models (`LindbladModel.two_mode` false, `_init_modes`; the fused CPU
kernel is `sse_fused_modes`, same scheme and noise).
The state is (N_q, N_r, N_f) (N_f = 1: no filter axis), and
    H_I(t) = g X_q X_r + J X_r X_f + Omega_q X_q + Omega_ro X_ro,  X_f(t) = a_f e^{-i w_f t} + h.c.,
X_ro = X_f when the readout line targets the filter (readout_mode 'filter'), else X_r.
  * Monitored channel: with a filter, the line sees the filter's output, so the record is
    sqrt(eta kappa_f) <a_f> dt + dZ, demodulated at the bare filter frequency w_f; the frame
    argument above holds unchanged with a_f for a_r and w_f for w_r (the interaction-picture
    phase e^{-i w_f t} of a_f goes into the isotropic noise, resp. the local oscillator). The
    filter decay kappa_f (1 + n_th,f) D[a_f] splits into the monitored eta kappa_f D[a_f] and the
    unmonitored remainder, both diffusive on a_f as above (still commutative noise: one
    operator). Without a filter the resonator is monitored as in the two-mode model.
  * Jumps: the transmon's channels; the resonator's own decay kappa_r (1 + n_th,r) D[a_r]
    (its internal loss with a filter; 0 on paper_purcell) and thermal kappa_r n_th,r D[a_r^dag];
    the filter's thermal kappa_f n_th,f D[a_f^dag]; white dephasing (gamma/2) D[n] as before.
    a_r, a_f, their adjoints and n carry only a global frame phase; a_q carries e^{-i w_n t}.
  * Low-frequency dephasing D[L], L = sqrt(gamma/2) sum_k l_k |k><k| ⊗ I_f (`dressed_number`:
    |k> the eigenvectors V of the transmon-resonator drift, real). It is unravelled as a random
    unitary phase kick per step, psi_lab -> V e^{-i sqrt(gamma/2) l dW} V^T psi_lab (dW real,
    E dW^2 = h, independent per noisy mode), applied after the record kick. For a diagonal L
    this is exact in mean: E[e^{-i c (l_a - l_b) dW}] = e^{-c^2 (l_a - l_b)^2 h / 2}, the D[L]
    decay of <a|rho|b> over h (dressed populations never change), so averaged over
    trajectories it adds D[L] rho, with Lie-splitting error O(h) against the rest of the step
    (L commutes with the a_f kick, and in the lab frame with the pair's drift; not with J X_r X_f,
    the drives, the other dissipators, nor without a filter with the a_r kick: weak order 1). In the interaction picture the kick is
    P V e^{-i theta} V^T P^*, P = e^{i H0 t} restricted to the pair (the filter's own phase
    cancels), at the step's end: this carries the phases e^{i (E_a - E_b) t} of L_I(t). It is
    unitary, so it neither changes the norm nor the record, and it costs two real
    (N_q N_r)^2 matrix products per step (the rest of the step is local shifts). Every kick
    takes one extra standard normal per step and noisy mode (the last columns of `normals`).

Backends: 'auto' and 'numba' run the fused numba kernels (`sse_fused` for the two-mode model,
`sse_fused_modes` otherwise) when numba is installed and jax runs on the CPU, with the noise jax
draws from the same PRNG streams (`run`) or the noise given (`run_with_noise`); storing states
and `extra_diag` take the jax path.
"""

from __future__ import annotations

import numpy as np

from ..jax64 import jax, jnp
from ..simulation.drives import drive_values
from ..physics.operators import LindbladModel, lab_hamiltonian_parts, lab_operators

from .sse_ops import axpy, lower_op, raise_op, scaled, x_act
from .sse_problem import THRESHOLD_STREAM, Measurement, TimeGrid, Trajectories

__all__ = ["SSEIntegrator", "dressed_pair_basis"]


def dressed_pair_basis(model: LindbladModel, modes) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(V, {mode: l}) for modes 'q' / 'r': the real orthogonal eigenvectors V (columns, lab frame,
    basis q * N_r + r) of the transmon-resonator H_drift and the dressed numbers
    l_k = <k|n_mode|k>, so that `physics.operators.dressed_number` = V diag(l) V^T (tensor I_f):
    the same eigh of the same matrix (tests/readout/test_readout_sse_filter.py checks it)."""
    pair = model.replace(n_f=1) if model.has_filter else model
    _, vecs = np.linalg.eigh(lab_hamiltonian_parts(pair)[0])
    ops = lab_operators(pair)
    return vecs, {m: np.einsum("ak,ab,bk->k", vecs, ops[f"n_{m}"], vecs) for m in modes}


class SSEIntegrator:
    """Batched, seeded SSE integrator for one model, measurement, grid and drive pair.

    `run(psi0, keys)` integrates trajectories b from psi0[b] ((B, N_q, N_r), interaction
    picture at t0) with the noise of jax PRNG key keys[b]; noise is drawn per trajectory
    and record bin from fold_in(key, bin), so a trajectory does not depend on its batch.
    `run_with_noise(psi0, normals, uniforms)` takes the standard normals
    (n_bins, n_sub, B, n_normals) and uniforms (n_bins, n_sub, B, 2) explicitly (for
    convergence tests on one Brownian path). `milstein=False` drops the second-order
    kick term (Euler-Maruyama, strong order 1/2; for tests only). `extra_diag` adds a
    static diagonal term (N_q, N_r) to H_I (analytic tests: a qubit-dependent cavity
    frequency)."""

    def __init__(
        self,
        model: LindbladModel,
        grid: TimeGrid,
        measurement: Measurement = Measurement(),
        *,
        drive_q=None,
        drive_r=None,
        extra_diag: np.ndarray | None = None,
        store_states: bool = False,
        milstein: bool = True,
        backend: str = "auto",
    ):
        self.model, self.grid, self.measurement = model, grid, measurement
        self.store_states = store_states
        nq, nr = model.n_q, model.n_r
        h = grid.dt
        t_half = grid.t0 + 0.5 * h * np.arange(2 * grid.n_steps + 1)
        self._om_q = jnp.asarray(drive_values(drive_q, t_half))
        self._om_r = jnp.asarray(drive_values(drive_r, t_half))
        if not model.two_mode:  # a Purcell filter or low-frequency dephasing: `_init_modes`
            self._init_modes(extra_diag, milstein, backend)
            return

        # padded ladder coefficients: c[n] = <n|a|n+1> (c[N-1] = 0)
        sq = np.append(np.sqrt(np.arange(1, nq, dtype=np.float64)), 0.0)
        sr = np.append(np.sqrt(np.arange(1, nr, dtype=np.float64)), 0.0)
        w_tr = np.append(model.transmon_transitions(), 0.0)
        sr_c = (jnp.asarray(sr)[None, :, None], jnp.zeros((1, nr, 1)))
        g, w_r = model.g, model.omega_r
        nqv = np.arange(nq, dtype=np.float64)[:, None] * np.ones((1, nr))
        nrv = np.ones((nq, 1)) * np.arange(nr, dtype=np.float64)[None, :]
        up_q = np.where(nqv < nq - 1, nqv + 1.0, 0.0)
        up_r = np.where(nrv < nr - 1, nrv + 1.0, 0.0)

        # diffusive channels (all proportional to a_r)
        eta = measurement.eta
        kap_tot = model.kappa_r * (1.0 + model.nth_r)
        kap_mon = eta * model.kappa_r
        kap_un = max(kap_tot - kap_mon, 0.0)
        hetero = measurement.scheme == "heterodyne"
        s_mon = complex(np.sqrt(kap_mon) * (1.0 if hetero else np.exp(-1j * measurement.phase)))
        s_un = float(np.sqrt(kap_un))
        n_norm = (2 if hetero else 1) + (2 if kap_un > 0 else 0)
        self.n_normals = n_norm
        ito = 0.0 if hetero else s_mon**2 * h
        sqh = float(np.sqrt(0.5 * h))

        # jump channels: (rate, kind, L^dag L diagonal)
        chans = []
        kq_dn = model.kappa_q * (1.0 + model.nth_q)
        kq_up = model.kappa_q * model.nth_q
        kr_up = model.kappa_r * model.nth_r
        for rate, kind, diag in (
            (kq_dn, "aq", nqv),
            (kq_up, "aqd", up_q),
            (0.5 * model.gamma_q, "nq", nqv**2),
            (kr_up, "ard", up_r),
            (0.5 * model.gamma_r, "nr", nrv**2),
        ):
            if rate > 0:
                chans.append((float(rate), kind, diag))
        self.jump_channels = tuple(k for _, k, _ in chans)
        k_jump = sum((r * d for r, _, d in chans), np.zeros((nq, nr)))
        half_k = jnp.asarray(0.5 * (kap_tot * nrv + k_jump))[:, :, None]
        k_jump_j = jnp.asarray(k_jump)[:, :, None]
        chan_diag = [jnp.asarray(r * d)[:, :, None] for r, _, d in chans]
        nqv_j, nrv_j = jnp.asarray(nqv)[:, :, None], jnp.asarray(nrv)[:, :, None]
        ediag = None if extra_diag is None else jnp.asarray(np.asarray(extra_diag, dtype=np.float64))[:, :, None]
        has_q = bool(np.any(np.asarray(self._om_q) != 0.0)) or g != 0.0

        def deriv(psi, cq, cr, om_q, om_r):
            # A psi = -i H_I psi - (K/2) psi, H_I = X_r (g X_q + Omega_r) + Omega_q X_q (+ diag)
            v = (om_r * psi[0], om_r * psi[1])
            if has_q:
                u = x_act(psi, cq, 0)
                v = axpy(g, u, v)
            hv = x_act(v, cr, 1)
            if has_q:
                hv = axpy(om_q, u, hv)
            if ediag is not None:
                hv = (hv[0] + ediag * psi[0], hv[1] + ediag * psi[1])
            return (hv[1] - half_k * psi[0], -hv[0] - half_k * psi[1])

        def a_r(psi):
            return lower_op(psi, sr_c, 1)

        def apply_jump(psi, kind, cq_end):
            if kind == "aq":
                return lower_op(psi, cq_end, 0)
            if kind == "aqd":
                return raise_op(psi, cq_end, 0)
            if kind == "nq":
                return (nqv_j * psi[0], nqv_j * psi[1])
            if kind == "ard":
                return raise_op(psi, sr_c, 1)
            return (nrv_j * psi[0], nrv_j * psi[1])

        def jump_rate(psi):
            return jnp.sum((psi[0] ** 2 + psi[1] ** 2) * k_jump_j, axis=(0, 1))

        def bsum(x):
            return jnp.sum(x, axis=(0, 1))

        def traj_step(carry, noise, shared):
            psi, lam, thr, rate_prev, njump = carry
            normals, unis = noise
            cqs, crs, oq, orr = shared
            k1 = deriv(psi, cqs[0], crs[0], oq[0], orr[0])
            k2 = deriv(axpy(0.5 * h, k1, psi), cqs[1], crs[1], oq[1], orr[1])
            k3 = deriv(axpy(0.5 * h, k2, psi), cqs[1], crs[1], oq[1], orr[1])
            k4 = deriv(axpy(h, k3, psi), cqs[2], crs[2], oq[2], orr[2])
            psi_d = tuple(psi[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(2))
            apsi = a_r(psi_d)
            # record drift: trapezoid of <a_r> over the step (start state, and the state
            # after the deterministic part), so the record is not shifted by h/2
            a0 = a_r(psi)
            nd = bsum(psi_d[0] ** 2 + psi_d[1] ** 2)
            al = (
                0.5 * (bsum(psi_d[0] * apsi[0] + psi_d[1] * apsi[1]) / nd + bsum(psi[0] * a0[0] + psi[1] * a0[1])),
                0.5 * (bsum(psi_d[0] * apsi[1] - psi_d[1] * apsi[0]) / nd + bsum(psi[0] * a0[1] - psi[1] * a0[0])),
            )
            if hetero:
                sig = (s_mon.real * al[0], s_mon.real * al[1])
                dj1 = (sig[0] * h + sqh * normals[:, 0], sig[1] * h + sqh * normals[:, 1])
                dv = (s_mon.real * dj1[0], -s_mon.real * dj1[1])  # s conj(dJ)
                col = 2
            else:
                sig = (2.0 * (s_mon.real * al[0] - s_mon.imag * al[1]), jnp.zeros_like(al[0]))
                dj1 = (sig[0] * h + np.sqrt(h) * normals[:, 0], jnp.zeros_like(al[0]))
                dv = (s_mon.real * dj1[0], s_mon.imag * dj1[0])
                col = 1
            if kap_un > 0:
                dz2 = (s_un * al[0] * h + sqh * normals[:, col], s_un * al[1] * h + sqh * normals[:, col + 1])
                dv = (dv[0] + s_un * dz2[0], dv[1] - s_un * dz2[1])
            m2 = (0.5 * (dv[0] ** 2 - dv[1] ** 2 - np.real(ito)), 0.5 * (2.0 * dv[0] * dv[1] - np.imag(ito)))
            a1 = scaled(dv, apsi)
            if milstein:
                a2 = scaled(m2, a_r(apsi))
                psi_k = (psi_d[0] + a1[0] + a2[0], psi_d[1] + a1[1] + a2[1])
            else:  # Euler-Maruyama kick (order 1/2), kept for the convergence test
                psi_k = (psi_d[0] + a1[0], psi_d[1] + a1[1])
            inv = jax.lax.rsqrt(bsum(psi_k[0] ** 2 + psi_k[1] ** 2))
            psi_k = (psi_k[0] * inv, psi_k[1] * inv)
            if chans:
                rate_new = jump_rate(psi_k)
                lam = lam + 0.5 * h * (rate_prev + rate_new)
                fire = lam >= thr
                p = psi_k[0] ** 2 + psi_k[1] ** 2
                w = jnp.cumsum(jnp.stack([bsum(p * d) for d in chan_diag]), axis=0)
                pick = jnp.minimum(jnp.sum(w < unis[:, 0] * w[-1], axis=0), len(chans) - 1)
                jr, ji = jnp.zeros_like(p), jnp.zeros_like(p)
                for k, (_, kind, _) in enumerate(chans):
                    cand = apply_jump(psi_k, kind, cqs[2])
                    sel = pick == k
                    jr = jnp.where(sel, cand[0], jr)
                    ji = jnp.where(sel, cand[1], ji)
                jinv = jax.lax.rsqrt(bsum(jr**2 + ji**2))
                psi_k = (jnp.where(fire, jr * jinv, psi_k[0]), jnp.where(fire, ji * jinv, psi_k[1]))
                lam = jnp.where(fire, 0.0, lam)
                thr = jnp.where(fire, -jnp.log1p(-unis[:, 1]), thr)
                rate_prev = jnp.where(fire, jump_rate(psi_k), rate_new)
                njump = njump + fire.astype(njump.dtype)
            return (psi_k, lam, thr, rate_prev, njump), (dj1, (sig[0] * h, sig[1] * h))

        # traj_step is written for a trailing trajectory axis (states (N_q, N_r, B), scalars
        # (B,)): measured faster on CPU than vmap of a per-trajectory step (which moves the
        # batch axis around the shifts); the per-trajectory noise streams use vmap.
        batched_step = traj_step
        t0, n_sub = grid.t0, grid.n_sub

        # Time-only coefficients for every step, precomputed in numpy and fed to the scan as
        # inputs: inside the loop XLA would fuse cos/sin into every elementwise consumer and
        # recompute them per state element (measured ~8x slower).
        ts = t0 + h * (np.arange(grid.n_steps)[:, None] + np.array([0.0, 0.5, 1.0])[None, :])
        ph_q = np.exp(-1j * w_tr[None, None, :] * ts[:, :, None]) * sq[None, None, :]
        ph_r = np.exp(-1j * w_r * ts)
        om_q_np, om_r_np = np.asarray(self._om_q), np.asarray(self._om_r)
        idx = 2 * np.arange(grid.n_steps)[:, None] + np.arange(3)[None, :]
        coeffs = (
            ph_q.real.reshape(grid.n_bins, n_sub, 3, nq),
            ph_q.imag.reshape(grid.n_bins, n_sub, 3, nq),
            ph_r.real.reshape(grid.n_bins, n_sub, 3),
            ph_r.imag.reshape(grid.n_bins, n_sub, 3),
            om_q_np[idx].reshape(grid.n_bins, n_sub, 3),
            om_r_np[idx].reshape(grid.n_bins, n_sub, 3),
        )
        self._coeffs = tuple(jnp.asarray(c) for c in coeffs)
        self.backend = _choose_backend(backend, "store states or take extra_diag" if store_states or extra_diag is not None
                                       else None)
        if self.backend == "numba":
            from .sse_fused import KINDS, run_batch

            self._fused_fn = run_batch
            self._fused_shape = (nq, nr)
            self._fused = dict(
                cq=np.ascontiguousarray(ph_q), cr=np.ascontiguousarray(ph_r),
                om_q=np.ascontiguousarray(om_q_np[idx]), om_r=np.ascontiguousarray(om_r_np[idx]),
                sr=sr, half_k=np.ascontiguousarray(0.5 * (kap_tot * nrv + k_jump)), k_jump=np.ascontiguousarray(k_jump),
                chan_diag=np.ascontiguousarray(np.stack([r * d for r, _, d in chans]) if chans else np.zeros((0, nq, nr))),
                chan_kind=np.array([KINDS[k] for _, k, _ in chans], dtype=np.int64),
                g=float(g), h=float(h), n_sub=int(n_sub), s_mon=complex(s_mon), s_un=float(s_un), hetero=bool(hetero),
                milstein=bool(milstein), ito=complex(ito), has_q=bool(has_q))

        def shared_from(cf):
            cqr, cqi, prr, pri, oq, orr = cf
            cqs = tuple((cqr[i][:, None, None], cqi[i][:, None, None]) for i in range(3))
            crs = tuple((sr_c[0] * prr[i], sr_c[0] * pri[i]) for i in range(3))
            return (cqs, crs, oq, orr)

        self._compile(batched_step, shared_from, n_norm, bool(chans), k_jump_j, 2)

    def _init_modes(self, extra_diag, milstein: bool, backend: str):
        """The step of a model with a Purcell filter or low-frequency dephasing (module
        docstring, "Filter and low-frequency models"): states (N_q, N_r[, N_f], B), the monitored
        mode the filter when there is one (else the resonator), low-frequency dephasing as a
        random unitary phase kick in the dressed basis."""
        model, grid, measurement = self.model, self.grid, self.measurement
        dims = model.mode_levels
        nd = len(dims)
        filt = model.has_filter
        on_filter = filt and model.readout_mode == "filter"
        mon = 2 if filt else 1  # monitored mode: the filter's output, else the resonator's
        h = grid.dt
        nq, nr = model.n_q, model.n_r
        g, jc = model.g, model.j

        def along(axis, vec):
            shape = [1] * nd
            shape[axis] = dims[axis]
            return np.reshape(vec, shape) * np.ones(dims)

        level = [along(a, np.arange(dims[a], dtype=np.float64)) for a in range(nd)]
        up = [np.where(level[a] < dims[a] - 1, level[a] + 1.0, 0.0) for a in range(nd)]

        def ladder(axis):  # unphased (re, im) of c[n] = <n|a|n+1> (c[N-1] = 0), over (dims, B)
            shape = [1] * (nd + 1)
            shape[axis] = dims[axis]
            c = np.append(np.sqrt(np.arange(1, dims[axis], dtype=np.float64)), 0.0)
            return (jnp.asarray(c.reshape(shape)), jnp.zeros(shape))

        c_r, c_m = ladder(1), ladder(mon)
        c_f = ladder(2) if filt else None
        sq = np.append(np.sqrt(np.arange(1, nq, dtype=np.float64)), 0.0)
        w_tr = np.append(model.transmon_transitions(), 0.0)

        # diffusive channels: the monitored mode's decay, all proportional to its a
        eta = measurement.eta
        kappa_m, nth_m = (model.kappa_f, model.nth_f) if filt else (model.kappa_r, model.nth_r)
        kap_tot = kappa_m * (1.0 + nth_m)
        kap_mon = eta * kappa_m
        kap_un = max(kap_tot - kap_mon, 0.0)
        hetero = measurement.scheme == "heterodyne"
        s_mon = complex(np.sqrt(kap_mon) * (1.0 if hetero else np.exp(-1j * measurement.phase)))
        s_un = float(np.sqrt(kap_un))
        n_diff = (2 if hetero else 1) + (2 if kap_un > 0 else 0)
        ito = 0.0 if hetero else s_mon**2 * h
        sqh = float(np.sqrt(0.5 * h))

        # jump channels: (rate, kind, L^dag L diagonal); with a filter the resonator's own
        # (internal) loss is unmonitored and jumps, the filter's thermal partner too
        table = [
            (model.kappa_q * (1.0 + model.nth_q), "aq", level[0]),
            (model.kappa_q * model.nth_q, "aqd", up[0]),
            (0.5 * model.gamma_q if model.noise_q == "white" else 0.0, "nq", level[0] ** 2),
            (model.kappa_r * (1.0 + model.nth_r) if filt else 0.0, "ar", level[1]),
            (model.kappa_r * model.nth_r, "ard", up[1]),
            (0.5 * model.gamma_r if model.noise_r == "white" else 0.0, "nr", level[1] ** 2),
        ]
        if filt:
            table.append((model.kappa_f * model.nth_f, "afd", up[2]))
        chans = [(float(r), k, d) for r, k, d in table if r > 0]
        self.jump_channels = tuple(k for _, k, _ in chans)
        k_jump = sum((r * d for r, _, d in chans), np.zeros(dims))
        half_k = jnp.asarray(0.5 * (kap_tot * level[mon] + k_jump))[..., None]
        k_jump_j = jnp.asarray(k_jump)[..., None]
        chan_diag = [jnp.asarray(r * d)[..., None] for r, _, d in chans]
        level_j = [jnp.asarray(x)[..., None] for x in level]

        # low-frequency dephasing: a phase kick exp(-i sum_k c_k l_k dW_k) in the dressed basis
        lf = [m for m in ("q", "r") if getattr(model, f"noise_{m}") == "low_frequency" and getattr(model, f"gamma_{m}") > 0]
        self.dephasing_kicks = tuple(lf)
        n_norm = n_diff + len(lf)
        self.n_normals = n_norm
        d_pair = nq * nr
        if lf:
            vecs, weights = dressed_pair_basis(model, lf)
            lw = [jnp.asarray(np.sqrt(0.5 * getattr(model, f"gamma_{m}")) * weights[m])[:, None] for m in lf]
            v_j, vt_j = jnp.asarray(vecs), jnp.asarray(np.ascontiguousarray(vecs.T))
            sqrt_h = float(np.sqrt(h))
        ediag = None if extra_diag is None else jnp.asarray(np.asarray(extra_diag, dtype=np.float64))[..., None]
        om_q_np, om_r_np = np.asarray(self._om_q), np.asarray(self._om_r)
        has_q = bool(np.any(om_q_np != 0.0)) or g != 0.0
        axes = tuple(range(nd))

        def bsum(x):
            return jnp.sum(x, axis=axes)

        def deriv(psi, cq, cr, cf, om_q, om_r):
            # A psi = -i H_I psi - (K/2) psi,
            # H_I = X_r (g X_q + J X_f + Omega_ro [on the resonator]) + Omega_q X_q + Omega_ro X_f [on the filter]
            inner = None
            if has_q:
                u = x_act(psi, cq, 0)
                inner = (g * u[0], g * u[1])
            if filt:
                w = x_act(psi, cf, 2)
                inner = (jc * w[0], jc * w[1]) if inner is None else axpy(jc, w, inner)
            if not on_filter:
                drv = (om_r * psi[0], om_r * psi[1])
                inner = drv if inner is None else (inner[0] + drv[0], inner[1] + drv[1])
            hv = x_act(inner, cr, 1)
            if has_q:
                hv = (hv[0] + om_q * u[0], hv[1] + om_q * u[1])
            if on_filter:
                hv = (hv[0] + om_r * w[0], hv[1] + om_r * w[1])
            if ediag is not None:
                hv = (hv[0] + ediag * psi[0], hv[1] + ediag * psi[1])
            return (hv[1] - half_k * psi[0], -hv[0] - half_k * psi[1])

        def a_m(psi):
            return lower_op(psi, c_m, mon)

        def apply_jump(psi, kind, cq_end):
            if kind == "aq":
                return lower_op(psi, cq_end, 0)
            if kind == "aqd":
                return raise_op(psi, cq_end, 0)
            if kind == "nq":
                return (level_j[0] * psi[0], level_j[0] * psi[1])
            if kind == "ar":
                return lower_op(psi, c_r, 1)
            if kind == "ard":
                return raise_op(psi, c_r, 1)
            if kind == "nr":
                return (level_j[1] * psi[0], level_j[1] * psi[1])
            return raise_op(psi, c_f, 2)  # afd

        def jump_rate(psi):
            return bsum((psi[0] ** 2 + psi[1] ** 2) * k_jump_j)

        def lf_kick(psi, frame, dws):
            # psi_I -> e^{i H0 t} V e^{-i theta} V^T e^{-i H0 t} psi_I at the step's end, theta =
            # sum_k c_k l_k dW_k per dressed pair state (V real: the drift is real symmetric); the
            # filter's own frame phase cancels (the kick is the identity on the filter)
            shape = psi[0].shape
            x = (frame[0] * psi[0] + frame[1] * psi[1], frame[0] * psi[1] - frame[1] * psi[0])  # conj(P) psi
            y = tuple(jnp.reshape(vt_j @ jnp.reshape(c, (d_pair, -1)), (d_pair, -1, shape[-1])) for c in x)
            theta = sum(c * dw[None, :] for c, dw in zip(lw, dws))[:, None, :]
            cs, sn = jnp.cos(theta), jnp.sin(theta)
            z = (y[0] * cs + y[1] * sn, y[1] * cs - y[0] * sn)
            w = tuple(jnp.reshape(v_j @ jnp.reshape(c, (d_pair, -1)), shape) for c in z)
            return (frame[0] * w[0] - frame[1] * w[1], frame[0] * w[1] + frame[1] * w[0])

        def traj_step(carry, noise, shared):
            psi, lam, thr, rate_prev, njump = carry
            normals, unis = noise
            cqs, crs, cfs, oq, orr, frame = shared
            k1 = deriv(psi, cqs[0], crs[0], cfs[0], oq[0], orr[0])
            k2 = deriv(axpy(0.5 * h, k1, psi), cqs[1], crs[1], cfs[1], oq[1], orr[1])
            k3 = deriv(axpy(0.5 * h, k2, psi), cqs[1], crs[1], cfs[1], oq[1], orr[1])
            k4 = deriv(axpy(h, k3, psi), cqs[2], crs[2], cfs[2], oq[2], orr[2])
            psi_d = tuple(psi[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(2))
            apsi = a_m(psi_d)
            a0 = a_m(psi)
            nd_ = bsum(psi_d[0] ** 2 + psi_d[1] ** 2)
            al = (
                0.5 * (bsum(psi_d[0] * apsi[0] + psi_d[1] * apsi[1]) / nd_ + bsum(psi[0] * a0[0] + psi[1] * a0[1])),
                0.5 * (bsum(psi_d[0] * apsi[1] - psi_d[1] * apsi[0]) / nd_ + bsum(psi[0] * a0[1] - psi[1] * a0[0])),
            )
            if hetero:
                sig = (s_mon.real * al[0], s_mon.real * al[1])
                dj1 = (sig[0] * h + sqh * normals[:, 0], sig[1] * h + sqh * normals[:, 1])
                dv = (s_mon.real * dj1[0], -s_mon.real * dj1[1])  # s conj(dJ)
                col = 2
            else:
                sig = (2.0 * (s_mon.real * al[0] - s_mon.imag * al[1]), jnp.zeros_like(al[0]))
                dj1 = (sig[0] * h + np.sqrt(h) * normals[:, 0], jnp.zeros_like(al[0]))
                dv = (s_mon.real * dj1[0], s_mon.imag * dj1[0])
                col = 1
            if kap_un > 0:
                dz2 = (s_un * al[0] * h + sqh * normals[:, col], s_un * al[1] * h + sqh * normals[:, col + 1])
                dv = (dv[0] + s_un * dz2[0], dv[1] - s_un * dz2[1])
            m2 = (0.5 * (dv[0] ** 2 - dv[1] ** 2 - np.real(ito)), 0.5 * (2.0 * dv[0] * dv[1] - np.imag(ito)))
            a1 = scaled(dv, apsi)
            if milstein:
                a2 = scaled(m2, a_m(apsi))
                psi_k = (psi_d[0] + a1[0] + a2[0], psi_d[1] + a1[1] + a2[1])
            else:
                psi_k = (psi_d[0] + a1[0], psi_d[1] + a1[1])
            if lf:  # unitary, and it commutes with the kick (a_f), resp. acts after it (a_r)
                psi_k = lf_kick(psi_k, frame, [sqrt_h * normals[:, n_diff + k] for k in range(len(lf))])
            inv = jax.lax.rsqrt(bsum(psi_k[0] ** 2 + psi_k[1] ** 2))
            psi_k = (psi_k[0] * inv, psi_k[1] * inv)
            if chans:
                rate_new = jump_rate(psi_k)
                lam = lam + 0.5 * h * (rate_prev + rate_new)
                fire = lam >= thr
                p = psi_k[0] ** 2 + psi_k[1] ** 2
                wts = jnp.cumsum(jnp.stack([bsum(p * d) for d in chan_diag]), axis=0)
                pick = jnp.minimum(jnp.sum(wts < unis[:, 0] * wts[-1], axis=0), len(chans) - 1)
                jr, ji = jnp.zeros_like(p), jnp.zeros_like(p)
                for k, (_, kind, _) in enumerate(chans):
                    cand = apply_jump(psi_k, kind, cqs[2])
                    sel = pick == k
                    jr = jnp.where(sel, cand[0], jr)
                    ji = jnp.where(sel, cand[1], ji)
                jinv = jax.lax.rsqrt(bsum(jr**2 + ji**2))
                psi_k = (jnp.where(fire, jr * jinv, psi_k[0]), jnp.where(fire, ji * jinv, psi_k[1]))
                lam = jnp.where(fire, 0.0, lam)
                thr = jnp.where(fire, -jnp.log1p(-unis[:, 1]), thr)
                rate_prev = jnp.where(fire, jump_rate(psi_k), rate_new)
                njump = njump + fire.astype(njump.dtype)
            return (psi_k, lam, thr, rate_prev, njump), (dj1, (sig[0] * h, sig[1] * h))

        # time-only coefficients per step (index 0: t_n, 1: t_n + h/2, 2: t_n + h), as numpy inputs
        n_bins, n_sub = grid.n_bins, grid.n_sub
        ts = grid.t0 + h * (np.arange(grid.n_steps)[:, None] + np.array([0.0, 0.5, 1.0])[None, :])
        ph_q = np.exp(-1j * w_tr[None, None, :] * ts[:, :, None]) * sq[None, None, :]
        ph_r = np.exp(-1j * model.omega_r * ts)
        ph_f = np.exp(-1j * model.omega_f * ts)
        idx = 2 * np.arange(grid.n_steps)[:, None] + np.arange(3)[None, :]
        t_end = ts[:, 2]
        e_q = np.exp(1j * model.transmon_energies()[None, :] * t_end[:, None])  # e^{i E_q(n) t}
        e_r = np.exp(1j * model.omega_r * np.arange(nr, dtype=np.float64)[None, :] * t_end[:, None])
        parts = [ph_q.real, ph_q.imag, ph_r.real, ph_r.imag, ph_f.real, ph_f.imag, om_q_np[idx], om_r_np[idx]]
        if lf:
            parts += [e_q.real, e_q.imag, e_r.real, e_r.imag]
        self._coeffs = tuple(jnp.asarray(c.reshape((n_bins, n_sub) + c.shape[1:])) for c in parts)
        self.backend = _choose_backend(backend, "store states or take extra_diag" if self.store_states or extra_diag is not None
                                       else None)
        if self.backend == "numba":
            from .sse_fused_modes import KINDS_MODES, run_batch_modes

            ladder_np = [np.append(np.sqrt(np.arange(1, n, dtype=np.float64)), 0.0) for n in (nr, model.n_f)]
            if lf:
                v_np, vt_np = np.ascontiguousarray(vecs), np.ascontiguousarray(vecs.T)
                lw_np = np.ascontiguousarray(np.stack([np.sqrt(0.5 * getattr(model, f"gamma_{m}")) * weights[m] for m in lf]))
            else:
                v_np = vt_np = np.zeros((0, 0))
                lw_np = np.zeros((0, d_pair))
            full = (nq, nr, model.n_f)
            self._fused_fn = run_batch_modes
            self._fused_shape = full
            self._fused = dict(
                cq=np.ascontiguousarray(ph_q), cr=np.ascontiguousarray(ph_r), cf=np.ascontiguousarray(ph_f),
                om_q=np.ascontiguousarray(om_q_np[idx]), om_r=np.ascontiguousarray(om_r_np[idx]),
                e_q=np.ascontiguousarray(e_q), e_r=np.ascontiguousarray(e_r), sr=ladder_np[0], sf=ladder_np[1],
                half_k=np.ascontiguousarray(np.reshape(0.5 * (kap_tot * level[mon] + k_jump), full)),
                k_jump=np.ascontiguousarray(np.reshape(k_jump, full)),
                chan_diag=np.ascontiguousarray(np.stack([np.reshape(r * dg, full) for r, _, dg in chans]) if chans
                                               else np.zeros((0,) + full)),
                chan_kind=np.array([KINDS_MODES[k] for _, k, _ in chans], dtype=np.int64),
                v=v_np, vt=vt_np, lw=lw_np, g=float(g), jc=float(jc), h=float(h), n_sub=int(n_sub),
                s_mon=complex(s_mon), s_un=float(s_un), hetero=bool(hetero), milstein=bool(milstein), ito=complex(ito),
                has_q=bool(has_q), filt=bool(filt), on_filter=bool(on_filter), mon=int(mon), n_diff=int(n_diff))
        q_shape = (nq,) + (1,) * nd
        p_shape = (nq, nr) + (1,) * (nd - 1)

        def shared_from(cf):
            cqr, cqi, prr, pri, pfr, pfi, oq, orr = cf[:8]
            cqs = tuple((jnp.reshape(cqr[i], q_shape), jnp.reshape(cqi[i], q_shape)) for i in range(3))
            crs = tuple((c_r[0] * prr[i], c_r[0] * pri[i]) for i in range(3))
            cfs = tuple((c_f[0] * pfr[i], c_f[0] * pfi[i]) for i in range(3)) if filt else (None,) * 3
            frame = None
            if lf:
                eqr, eqi, err, eri = cf[8:]
                pq, pr = (eqr[:, None], eqi[:, None]), (err[None, :], eri[None, :])
                p = (pq[0] * pr[0] - pq[1] * pr[1], pq[0] * pr[1] + pq[1] * pr[0])
                frame = (jnp.reshape(p[0], p_shape), jnp.reshape(p[1], p_shape))
            return (cqs, crs, cfs, oq, orr, frame)

        self._compile(traj_step, shared_from, n_norm, bool(chans), k_jump_j, nd)

    def _compile(self, batched_step, shared_from, n_norm: int, has_jumps: bool, k_jump_j, nd: int):
        """The jitted runs (`run_keys`, `run_noise`) around one step function `batched_step`
        (carry, (normals, uniforms), shared) of states with `nd` mode axes and a trailing
        trajectory axis; `shared_from` turns one step's precomputed coefficients into its
        `shared` argument."""
        grid, store_states = self.grid, self.store_states
        n_sub = grid.n_sub
        chans = has_jumps
        axes = tuple(range(nd))
        to_batch_last = tuple(range(1, nd + 1)) + (0,)
        to_batch_first = (nd,) + axes
        states_order = (nd + 1, 0) + tuple(range(1, nd + 1))

        def draw_all(keys):
            """The noise of `run_keys`, as arrays: normals (B, n_bins, n_sub, n_norm), uniforms
            (B, n_bins, n_sub, 2) and first thresholds (B,) (same PRNG streams)."""
            def per_key(k):
                def per_bin(b):
                    k1, k2 = jax.random.split(jax.random.fold_in(k, b))
                    return jax.random.normal(k1, (n_sub, n_norm)), jax.random.uniform(k2, (n_sub, 2))

                nrm, un = jax.vmap(per_bin)(jnp.arange(grid.n_bins))
                thr = -jnp.log1p(-jax.random.uniform(jax.random.fold_in(k, THRESHOLD_STREAM)))
                return nrm, un, thr

            return jax.vmap(per_key)(keys)

        self._draw_all = jax.jit(draw_all)

        def bin_scan(carry, cf, normals, unis):
            def body(c, xs):
                cfj, nrm, un = xs
                return batched_step(c, (nrm, un), shared_from(cfj))

            carry, (dj, sig) = jax.lax.scan(body, carry, (cf, normals, unis))
            out = (jnp.sum(dj[0], 0) + 1j * jnp.sum(dj[1], 0), jnp.sum(sig[0], 0) + 1j * jnp.sum(sig[1], 0))
            if store_states:
                out = out + (carry[0][0] + 1j * carry[0][1],)
            return carry, out

        def init_carry(psi0, thr0):
            psi0 = jnp.transpose(psi0.astype(jnp.complex128), to_batch_last)
            psi0 = psi0 / jnp.sqrt(jnp.sum(jnp.abs(psi0) ** 2, axis=axes, keepdims=True))
            pair = (jnp.real(psi0), jnp.imag(psi0))
            nb = psi0.shape[-1]
            if chans:
                rate0 = jnp.sum((pair[0] ** 2 + pair[1] ** 2) * k_jump_j, axis=axes)
            else:
                rate0 = jnp.zeros(nb)
            return (pair, jnp.zeros(nb), thr0, rate0, jnp.zeros(nb, jnp.int32))

        def finish(carry, outs):
            rec = jnp.transpose(outs[0])
            sig = jnp.transpose(outs[1])
            psi = jnp.transpose(carry[0][0] + 1j * carry[0][1], to_batch_first)
            states = jnp.transpose(outs[2], states_order) if store_states else None
            return rec, sig, psi, carry[4], states

        def run_keys(psi0, keys, coeffs):
            thr0 = jax.vmap(lambda k: -jnp.log1p(-jax.random.uniform(jax.random.fold_in(k, THRESHOLD_STREAM))))(keys)
            carry = init_carry(psi0, thr0)

            def outer(c, xs):
                b, cf = xs

                def draw(k):
                    k1, k2 = jax.random.split(jax.random.fold_in(k, b))
                    return (jax.random.normal(k1, (n_sub, n_norm)), jax.random.uniform(k2, (n_sub, 2)))

                nrm, un = jax.vmap(draw)(keys)
                return bin_scan(c, cf, jnp.swapaxes(nrm, 0, 1), jnp.swapaxes(un, 0, 1))

            carry, outs = jax.lax.scan(outer, carry, (jnp.arange(grid.n_bins), coeffs))
            return finish(carry, outs)

        def run_noise(psi0, normals, unis, thr0, coeffs):
            carry = init_carry(psi0, thr0)

            def outer(c, xs):
                cf, nrm, un = xs
                return bin_scan(c, cf, nrm, un)

            carry, outs = jax.lax.scan(outer, carry, (coeffs, normals, unis))
            return finish(carry, outs)

        self._run_keys = jax.jit(run_keys)
        self._run_noise = jax.jit(run_noise)

    def _wrap(self, out) -> Trajectories:
        rec, sig, psi, jumps, states = (None if x is None else np.asarray(x) for x in out)
        return Trajectories(rec, sig, psi, jumps, states)

    def _run_fused(self, psi0, normals, unis, thr0) -> Trajectories:
        """The fused kernel (`sse_fused`, `sse_fused_modes`) on noise laid out per trajectory:
        normals (B, n_bins, n_sub, n_norm), uniforms (B, n_bins, n_sub, 2), thresholds (B,)."""
        psi0 = np.asarray(psi0, dtype=np.complex128)
        b = psi0.shape[0]
        psi0 = np.ascontiguousarray(psi0.reshape((b,) + self._fused_shape))
        rec, sig, psi, jumps = self._fused_fn(psi0, np.ascontiguousarray(normals, dtype=np.float64),
                                              np.ascontiguousarray(unis, dtype=np.float64),
                                              np.ascontiguousarray(thr0, dtype=np.float64), **self._fused)
        if not (np.all(np.isfinite(rec)) and np.all(np.isfinite(psi))):
            raise FloatingPointError("SSE (numba): non-finite state; rerun with backend='jax'")
        return Trajectories(rec, sig, psi.reshape((b,) + self.model.mode_levels), jumps, None)

    def run(self, psi0, keys) -> Trajectories:
        if self.backend == "numba":
            normals, unis, thr0 = (np.asarray(x) for x in self._draw_all(jnp.asarray(keys)))
            return self._run_fused(psi0, normals, unis, thr0)
        return self._wrap(self._run_keys(jnp.asarray(psi0), jnp.asarray(keys), self._coeffs))

    def run_with_noise(self, psi0, normals, uniforms=None, thresholds=None) -> Trajectories:
        """`run` with the noise given: normals (n_bins, n_sub, B, n_normals), uniforms
        (n_bins, n_sub, B, 2) (default 1/2) and first jump thresholds (B,) (default inf: no jump)."""
        normals = np.asarray(normals, dtype=np.float64)
        b = normals.shape[2]
        if uniforms is None:
            uniforms = np.full(normals.shape[:3] + (2,), 0.5)
        if thresholds is None:
            thresholds = np.full((b,), np.inf)
        if self.backend == "numba":
            return self._run_fused(psi0, np.moveaxis(normals, 2, 0), np.moveaxis(np.asarray(uniforms, dtype=np.float64), 2, 0),
                                   np.asarray(thresholds, dtype=np.float64))
        return self._wrap(
            self._run_noise(jnp.asarray(psi0), jnp.asarray(normals), jnp.asarray(uniforms), jnp.asarray(thresholds),
                            self._coeffs)
        )


def _choose_backend(backend: str, jax_only: str | None) -> str:
    """'numba' (the fused kernel of sse_fused) or 'jax' for 'auto' | 'numba' | 'jax': the
    simulator's rule (`simulation.backends.resolve_backend`: numba when installed and jax runs
    on the CPU), except that a run needing what only the jax path has (`jax_only` says what it
    is, as a verb phrase: store states, take an extra diagonal term, solve a filter model) takes jax."""
    if backend not in ("auto", "numba", "jax"):
        raise ValueError(f"SSE backend must be 'auto', 'numba' or 'jax', got {backend!r}")
    if jax_only:
        if backend == "numba":
            raise ValueError(f"SSE backend 'numba' does not {jax_only}; use backend='jax'")
        return "jax"
    from ..simulation.backends import resolve_backend

    return resolve_backend(backend)
