"""Fused CPU kernels (numba) for the forward solver: the same interaction-picture Lindblad
right-hand side as `rhs` and the same fixed-step Verner 7(6) step as `integrate`.

Why a second implementation: XLA's CPU code for this right-hand side runs every complex
shifted term as its own scalar loop (about 10 us per term on 15,625 elements, measured on our
2-core machines), so one Verner step costs about 3 ms. Here each right-hand side is four fused,
vectorisable loops over contiguous rows and a step costs about 1.2 ms (docs/benchmarks.md).
jax remains the reference, the differentiable path and the GPU path; the two agree to
round-off (tests/test_sim_backends.py).

Layout: rho is (D, D) complex128 with row index q * N_r + r. Units: t in ns, rad/ns.
fastmath lets LLVM vectorise complex arithmetic by ignoring IEEE inf/NaN special cases; the
caller checks the final state is finite.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["rhs", "interval"]

_JIT = dict(fastmath=True, nogil=True, cache=True)


@nb.njit(**_JIT)
def rhs(t, rho, omega_q, omega_r, out, u, m, cvec, c_dn, w, nq, nr, sq, sr, w_tr, consts, diag):
    """out = d rho_I / dt at time t (ns). Work buffers (no allocation per call): u, m (D, D);
    cvec (N_q + N_r - 2,) and c_dn (N_q, D) complex. w (D,): w[k] = sqrt(r + 1) for the
    resonator level r = k % N_r < N_r - 1, else 0. consts = [g, w_r, delta, kq_dn, kq_up,
    kr_dn, kr_up] (rad/ns)."""
    g, w_r, delta = consts[0], consts[1], consts[2]
    kq_dn, kq_up, kr_dn, kr_up = consts[3], consts[4], consts[5], consts[6]
    d = nq * nr
    cq = cvec[: nq - 1]  # <n| a_q(t) |n+1>
    cr = cvec[nq - 1:]  # <m| a_r(t) |m+1>
    for n in range(nq - 1):
        cq[n] = sq[n] * np.exp(-1j * w_tr[n] * t)
    phase_r = np.exp(-1j * w_r * t)
    for n in range(nr - 1):
        cr[n] = sr[n] * phase_r
    # u = X_q(t) rho
    for a in range(d):
        q = a // nr
        lo = cq[q] if q < nq - 1 else 0j
        up = np.conj(cq[q - 1]) if q > 0 else 0j
        ia = a + nr if q < nq - 1 else a
        ib = a - nr if q > 0 else a
        for k in range(d):
            u[a, k] = lo * rho[ia, k] + up * rho[ib, k]
    # m = -i H_I rho = -i [X_r(t) (g u + omega_r rho) + omega_q u]
    mq = -1j * omega_q
    for a in range(d):
        r = a % nr
        lo = cr[r] if r < nr - 1 else 0j
        up = np.conj(cr[r - 1]) if r > 0 else 0j
        ia = a + 1 if r < nr - 1 else a
        ib = a - 1 if r > 0 else a
        glo, gup = -1j * g * lo, -1j * g * up
        olo, oup = -1j * omega_r * lo, -1j * omega_r * up
        for k in range(d):
            m[a, k] = mq * u[a, k] + glo * u[ia, k] + olo * rho[ia, k] + gup * u[ib, k] + oup * rho[ib, k]
    # coefficients of the jumps: a_q rho a_q^dag carries e^{-i delta (i - j) t} (row level i,
    # column level j); the resonator's jumps are frame invariant
    # c_dn[i, k] = kq_dn sqrt(i+1) sqrt(j+1) e^{-i delta (i-j) t}, j = k // nr (0 on the top levels)
    c_dn[:, :] = 0.0
    for i in range(nq - 1):
        for j in range(nq - 1):
            c = kq_dn * sq[i] * sq[j] * np.exp(-1j * delta * (i - j) * t)
            for k in range(j * nr, (j + 1) * nr):
                c_dn[i, k] = c
    up_ratio = kq_up / kq_dn if kq_dn != 0.0 else 0.0
    # out = m + m^dag + diag o rho (anti-commutators, dephasing) + jumps, row by row
    for a in range(d):
        for k in range(d):
            out[a, k] = m[a, k] + np.conj(m[k, a]) + diag[a, k] * rho[a, k]
        i = a // nr
        if kq_dn != 0.0 and i < nq - 1:  # a_q rho a_q^dag
            for k in range(d - nr):
                out[a, k] += c_dn[i, k] * rho[a + nr, k + nr]
        if up_ratio != 0.0 and i > 0:  # a_q^dag rho a_q
            for k in range(d - nr):
                out[a, k + nr] += up_ratio * np.conj(c_dn[i - 1, k]) * rho[a - nr, k]
        if kr_dn != 0.0 and a < d - 1 and w[a] != 0.0:  # a_r rho a_r^dag
            ca = kr_dn * w[a]
            for k in range(d - 1):
                out[a, k] += (ca * w[k]) * rho[a + 1, k + 1]
        if kr_up != 0.0 and a > 0 and w[a - 1] != 0.0:  # a_r^dag rho a_r
            cb = kr_up * w[a - 1]
            for k in range(d - 1):
                out[a, k + 1] += (cb * w[k]) * rho[a - 1, k]


@nb.njit(**_JIT)
def _combine(y, ks, coeffs, n, scale, out):
    """out = y + scale * sum_{j < n} coeffs[j] ks[j]."""
    d = y.shape[0]
    for a in range(d):
        for k in range(d):
            out[a, k] = y[a, k]
        for j in range(n):
            c = scale * coeffs[j]
            if c != 0.0:
                for k in range(d):
                    out[a, k] += c * ks[j, a, k]


@nb.njit(**_JIT)
def interval(y, n0, dt, omega_q, omega_r, a_mat, b_vec, c_vec, e_vec, n_st, n_sol, with_error,
             nq, nr, sq, sr, w_tr, consts, diag, ks, yi, u, m, cvec, c_dn, w):
    """Advance y (D, D) in place by omega_q.shape[0] Verner steps from step index n0;
    omega_q/omega_r: drive values (rad/ns) at the stage times (steps, n_st). Returns the sum
    over steps of the Frobenius norm of the embedded local-error estimate (0 without)."""
    d = y.shape[0]
    err = 0.0
    for s in range(omega_q.shape[0]):
        n = n0 + s
        for i in range(n_st):
            _combine(y, ks, a_mat[i], i, dt, yi)
            rhs((n + c_vec[i]) * dt, yi, omega_q[s, i], omega_r[s, i], ks[i], u, m, cvec, c_dn, w, nq, nr,
                sq, sr, w_tr, consts, diag)
        if with_error:
            acc = 0.0
            for a in range(d):
                for k in range(d):
                    v = 0j
                    for j in range(n_st):
                        v += e_vec[j] * ks[j, a, k]
                    acc += v.real * v.real + v.imag * v.imag
            err += dt * np.sqrt(acc)
        _combine(y, ks, b_vec, n_sol, dt, yi)
        y[:, :] = yi
    return err
