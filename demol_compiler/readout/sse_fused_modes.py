"""Fused CPU kernel (numba) of the SSE step for the models with a Purcell filter or
low-frequency dephasing (`readout.sse`, "Filter and low-frequency models", `_init_modes`): the
same scheme and the same noise inputs as the jax path, so that given normals, uniforms and first
thresholds the two agree to round-off (tests/readout/test_readout_sse_fused_modes.py).

Per step and trajectory (state psi (N_q, N_r, N_f), N_f = 1 without a filter):
  1. RK4 of d psi/dt = (-i H_I - K/2) psi, H_I = X_r (g X_q + J X_f [+ Omega_ro]) + Omega_q X_q
     [+ Omega_ro X_f], every X a phase-weighted pair of shifted diagonals, no matrix; each stage
     is two fused passes (`_stage`) that also accumulate the RK4 sum and the next stage's input;
  2. record drift (trapezoid of <a_m>) and the Milstein kick with a_m, the monitored mode's
     lowering operator (the filter's, else the resonator's): `_lower`, `_kick`;
  3. low-frequency dephasing: psi -> P V e^{-i theta} V^T P^* psi (`_lf_kick`), V the real dressed
     pair basis (d = N_q N_r), P = e^{i H0 t} of the pair at the step's end, the filter axis and
     (re, im) a batch of 2 N_f columns: two real (d x d) @ (d x 2 N_f) products (BLAS dgemm
     through numba's np.dot: ~3x a hand-written loop here, measured);
  4. normalisation, waiting-time jump test (trapezoid of the total rate, Exp(1) thresholds).
Layout: the state is a pair of flat real arrays (re, im), index (n_q N_r + n_r) N_f + n_f, padded
with one zero block of N_r N_f entries on either side, so that every shift is a branch-free
contiguous loop of real arithmetic (X_q: a shift by N_r N_f with one coefficient per block, 0 at
the ends; X_r and X_f: shifts by N_f and 1, with a coefficient per position of a block that
vanishes where the shift would leave the mode). Measured at 5 x 25 x 4, one thread, against the
same kernel on complex128 arrays with one pass per operator: the step without the kick ~1.3x
faster (the kick's two products are most of the rest). Time-only
coefficients are precomputed per step (index 0: t_n, 1: t_n + h/2, 2: t_n + h); trajectories run
in parallel over the cores (prange). Units: ns, rad/ns.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["run_batch_modes", "KINDS_MODES"]

#: Jump-channel kinds of `sse._init_modes`, in the integer code the kernel takes.
KINDS_MODES = {"aq": 0, "aqd": 1, "nq": 2, "ar": 3, "ard": 4, "nr": 5, "afd": 6}

_JIT = dict(nogil=True, cache=True, fastmath=False)


@nb.njit(**_JIT)
def _stage(xr, xi, pr, pi, tr, ti, accr, acci, vr, vi, qr, qi, nq, blk, nf, cq, crl, crr, cfl, cfr, om_q, om_r, g, jc,
           half_k, has_q, filt, on_filter, stage, h):
    """One RK4 stage on padded flat (re, im) arrays (one zero block of N_r N_f = blk entries before
    and after the state, so that every shift reads in bounds): k = (-i H_I - K/2) x, then
    stage 0: acc = k, t = p + h/2 k; 1: acc += 2k, t = p + h/2 k; 2: acc += 2k, t = p + h k;
    3: t = p + h/6 (acc + k) (the RK4 step). cq (2, N_q): <n|a_q|n+1> (re, im), phase-weighted;
    crl (2, blk): the X_r lowering coefficient at each position of a block (0 at m = N_r - 1),
    crr the raising one (crr[j] = conj(crl[j - N_f]), 0 at m = 0), likewise cfl/cfr for X_f
    (shift 1). v = X_r's inner factor (g X_q + J X_f [+ Omega_ro]) x and q = Omega_q X_q x
    [+ Omega_ro X_f x]: scratch. x must not be t."""
    for n in range(nq):
        b = (n + 1) * blk
        lr, li = cq[0, n], cq[1, n]
        if n > 0:
            hr, hi = cq[0, n - 1], -cq[1, n - 1]
        else:
            hr, hi = 0.0, 0.0
        for j in range(blk):
            i = b + j
            x0, y0 = xr[i], xi[i]
            if has_q:
                xu, yu, xd, yd = xr[i + blk], xi[i + blk], xr[i - blk], xi[i - blk]
                ur = lr * xu - li * yu + (hr * xd - hi * yd)
                ui = lr * yu + li * xu + (hr * yd + hi * xd)
            else:
                ur, ui = 0.0, 0.0
            if filt:
                xu, yu, xd, yd = xr[i + 1], xi[i + 1], xr[i - 1], xi[i - 1]
                wr = cfl[0, j] * xu - cfl[1, j] * yu + (cfr[0, j] * xd - cfr[1, j] * yd)
                wi = cfl[0, j] * yu + cfl[1, j] * xu + (cfr[0, j] * yd + cfr[1, j] * xd)
            else:
                wr, wi = 0.0, 0.0
            a, c = g * ur + jc * wr, g * ui + jc * wi
            e, f = om_q * ur, om_q * ui
            if on_filter:
                e += om_r * wr
                f += om_r * wi
            else:
                a += om_r * x0
                c += om_r * y0
            vr[i], vi[i], qr[i], qi[i] = a, c, e, f
    for n in range(nq):
        b = (n + 1) * blk
        for j in range(blk):
            i = b + j
            xu, yu, xd, yd = vr[i + nf], vi[i + nf], vr[i - nf], vi[i - nf]
            hvr = crl[0, j] * xu - crl[1, j] * yu + (crr[0, j] * xd - crr[1, j] * yd) + qr[i]
            hvi = crl[0, j] * yu + crl[1, j] * xu + (crr[0, j] * yd + crr[1, j] * xd) + qi[i]
            kr = hvi - half_k[i] * xr[i]
            ki = -hvr - half_k[i] * xi[i]
            if stage == 0:
                accr[i], acci[i] = kr, ki
                tr[i], ti[i] = pr[i] + 0.5 * h * kr, pi[i] + 0.5 * h * ki
            elif stage == 1:
                accr[i] += 2.0 * kr
                acci[i] += 2.0 * ki
                tr[i], ti[i] = pr[i] + 0.5 * h * kr, pi[i] + 0.5 * h * ki
            elif stage == 2:
                accr[i] += 2.0 * kr
                acci[i] += 2.0 * ki
                tr[i], ti[i] = pr[i] + h * kr, pi[i] + h * ki
            else:
                tr[i] = pr[i] + (h / 6.0) * (accr[i] + kr)
                ti[i] = pi[i] + (h / 6.0) * (acci[i] + ki)


@nb.njit(**_JIT)
def _lower(pr, pi, ar, ai, coef, stride, lo, hi):
    """a = a_m psi on [lo, hi): a[i] = coef[i] psi[i + stride] (coef 0 where the monitored mode is
    at its top level); returns (<psi|a_m|psi> = sum conj(psi) a, <psi|psi>)."""
    sr = 0.0
    si = 0.0
    nrm = 0.0
    for i in range(lo, hi):
        x, y = pr[i], pi[i]
        u, v = coef[i] * pr[i + stride], coef[i] * pi[i + stride]
        ar[i], ai[i] = u, v
        sr += x * u + y * v
        si += x * v - y * u
        nrm += x * x + y * y
    return complex(sr, si), nrm


@nb.njit(**_JIT)
def _norm2(pr, pi, lo, hi):
    acc = 0.0
    for i in range(lo, hi):
        acc += pr[i] * pr[i] + pi[i] * pi[i]
    return acc


@nb.njit(**_JIT)
def _weighted(pr, pi, diag, lo, hi):
    acc = 0.0
    for i in range(lo, hi):
        acc += (pr[i] * pr[i] + pi[i] * pi[i]) * diag[i]
    return acc


@nb.njit(**_JIT)
def _kick(pr, pi, tr, ti, ar, ai, dv, m2, coef, stride, milstein, lo, hi):
    """psi = tmp + dv a_m tmp (+ m2 a_m^2 tmp, a_m^2 tmp = coef[i] a[i + stride]; a is 0 in the
    padding); returns <psi|psi>."""
    dr, di = dv.real, dv.imag
    mr, mi = m2.real, m2.imag
    nrm = 0.0
    for i in range(lo, hi):
        x = tr[i] + dr * ar[i] - di * ai[i]
        y = ti[i] + dr * ai[i] + di * ar[i]
        if milstein:
            u, v = coef[i] * ar[i + stride], coef[i] * ai[i + stride]
            x += mr * u - mi * v
            y += mr * v + mi * u
        pr[i], pi[i] = x, y
        nrm += x * x + y * y
    return nrm


@nb.njit(**_JIT)
def _lf_kick(pr, pi, fr, fi, v, vt, theta, x, y, nf, off):
    """psi -> P V e^{-i theta} V^T P^* psi on the (d, N_f) pair-by-filter view (from index off),
    P = (fr, fi) (d,); x, y (d, 2 N_f) scratch (columns: re of each filter level, then im).
    Returns <psi|psi> after it."""
    d = fr.shape[0]
    for j in range(d):
        a, c = fr[j], fi[j]
        for f in range(nf):
            k = off + j * nf + f
            x[j, f] = a * pr[k] + c * pi[k]  # conj(P) psi
            x[j, nf + f] = a * pi[k] - c * pr[k]
    np.dot(vt, x, y)  # y = V^T x
    for k in range(d):
        cs = np.cos(theta[k])
        sn = np.sin(theta[k])
        for f in range(nf):
            a, c = y[k, f], y[k, nf + f]
            y[k, f] = a * cs + c * sn
            y[k, nf + f] = c * cs - a * sn
    np.dot(v, y, x)  # x = V y
    nrm = 0.0
    for j in range(d):
        a, c = fr[j], fi[j]
        for f in range(nf):
            k = off + j * nf + f
            re, im = x[j, f], x[j, nf + f]
            u, w = a * re - c * im, a * im + c * re
            pr[k], pi[k] = u, w
            nrm += u * u + w * w
    return nrm


@nb.njit(**_JIT)
def _jump(pr, pi, outr, outi, kind, cq_end, sr, sf, nq, nr, nf, off):
    """out = L psi for jump kind (KINDS_MODES), unnormalised; cq_end (2, N_q) at the step's end."""
    blk = nr * nf
    for n in range(nq):
        for m in range(nr):
            for f in range(nf):
                i = off + (n * nr + m) * nf + f
                yr = 0.0
                yi = 0.0
                if kind == 0:  # a_q (phase-weighted)
                    if n + 1 < nq:
                        a, c = cq_end[0, n], cq_end[1, n]
                        yr = a * pr[i + blk] - c * pi[i + blk]
                        yi = a * pi[i + blk] + c * pr[i + blk]
                elif kind == 1:  # a_q^dag
                    if n > 0:
                        a, c = cq_end[0, n - 1], -cq_end[1, n - 1]
                        yr = a * pr[i - blk] - c * pi[i - blk]
                        yi = a * pi[i - blk] + c * pr[i - blk]
                elif kind == 2:  # n_q
                    yr, yi = n * pr[i], n * pi[i]
                elif kind == 3:  # a_r
                    if m + 1 < nr:
                        yr, yi = sr[m] * pr[i + nf], sr[m] * pi[i + nf]
                elif kind == 4:  # a_r^dag
                    if m > 0:
                        yr, yi = sr[m - 1] * pr[i - nf], sr[m - 1] * pi[i - nf]
                elif kind == 5:  # n_r
                    yr, yi = m * pr[i], m * pi[i]
                else:  # a_f^dag
                    if f > 0:
                        yr, yi = sf[f - 1] * pr[i - 1], sf[f - 1] * pi[i - 1]
                outr[i] = yr
                outi[i] = yi


@nb.njit(parallel=True, **_JIT)
def run_batch_modes(psi0, normals, unis, thr0, cq, cr, cf, om_q, om_r, e_q, e_r, sr, sf, half_k, k_jump, chan_diag,
                    chan_kind, v, vt, lw, g, jc, h, n_sub, s_mon, s_un, hetero, milstein, ito, has_q, filt, on_filter,
                    mon, n_diff):
    """Trajectories b = 0..B-1 from psi0[b] ((N_q, N_r, N_f), normalised here) with noise
    normals[b] (n_bins, n_sub, n_norm), unis[b] (n_bins, n_sub, 2), first jump threshold thr0[b].
    cq (n_steps, 3, N_q) complex: phase-weighted <n|a_q|n+1>; cr, cf (n_steps, 3) complex: the
    frame phases e^{-i w t} of a_r, a_f; om_q, om_r (n_steps, 3) drives; e_q (n_steps, N_q), e_r
    (n_steps, N_r): e^{i E t} at the step's end (low-frequency kick only); sr, sf: ladders
    sqrt(n+1) padded with 0; half_k, k_jump (N_q, N_r, N_f), chan_diag (n_chan, N_q, N_r, N_f);
    v, vt (d, d) the dressed pair basis and its transpose; lw (n_lf, d): sqrt(gamma/2) l_k per
    noisy mode (n_lf = 0: no kick); mon: 1 (resonator) or 2 (filter) monitored.
    Returns (records (B, n_bins) complex, signal (B, n_bins), final psi, jump counts)."""
    nb_traj = psi0.shape[0]
    nq, nr, nf = psi0.shape[1], psi0.shape[2], psi0.shape[3]
    n_bins = normals.shape[1]
    n_chan = chan_kind.shape[0]
    n_lf = lw.shape[0]
    d = nq * nr
    blk = nr * nf
    size = d * nf
    off, end, padded = blk, blk + size, size + 2 * blk  # the state lives in [off, end)
    # the monitored lowering operator on the flat index: a[i] = coef[i] psi[i + stride]
    stride = 1 if mon == 2 else nf
    mcoef = np.zeros(padded)
    hk = np.zeros(padded)
    k_flat = np.zeros(padded)
    diags = np.zeros((max(n_chan, 1), padded))
    for n in range(nq):
        for m in range(nr):
            for f in range(nf):
                i = off + (n * nr + m) * nf + f
                mcoef[i] = sf[f] if mon == 2 else sr[m]
                hk[i] = half_k[n, m, f]
                k_flat[i] = k_jump[n, m, f]
                for c in range(n_chan):
                    diags[c, i] = chan_diag[c, n, m, f]
    # time-independent ladder factors at each position of a block (0 at the top level)
    lad_r = np.zeros(blk)
    lad_f = np.zeros(blk)
    for m in range(nr):
        for f in range(nf):
            lad_r[m * nf + f] = sr[m]
            lad_f[m * nf + f] = sf[f]
    records = np.zeros((nb_traj, n_bins), np.complex128)
    signal = np.zeros((nb_traj, n_bins), np.complex128)
    final = np.zeros((nb_traj, nq, nr, nf), np.complex128)
    jumps = np.zeros(nb_traj, np.int64)
    sqh = np.sqrt(0.5 * h)
    sqrt_h = np.sqrt(h)
    col = 2 if hetero else 1
    s_re, s_im = s_mon.real, s_mon.imag
    for b in nb.prange(nb_traj):
        src = psi0[b].reshape(size)
        pr, pi = np.zeros(padded), np.zeros(padded)
        for i in range(size):
            pr[off + i] = src[i].real
            pi[off + i] = src[i].imag
        inv = 1.0 / np.sqrt(_norm2(pr, pi, off, end))
        for i in range(off, end):
            pr[i] *= inv
            pi[i] *= inv
        t1r, t1i = np.zeros(padded), np.zeros(padded)
        t2r, t2i = np.zeros(padded), np.zeros(padded)
        accr, acci = np.zeros(padded), np.zeros(padded)
        vr, vi = np.zeros(padded), np.zeros(padded)
        qr, qi = np.zeros(padded), np.zeros(padded)
        ar, ai = np.zeros(padded), np.zeros(padded)
        xs = np.empty((d, 2 * nf))
        ys = np.empty((d, 2 * nf))
        theta = np.zeros(d)
        fr, fi = np.empty(d), np.empty(d)
        cqs = np.empty((3, 2, nq))
        crl = np.zeros((3, 2, blk))
        crr = np.zeros((3, 2, blk))
        cfl = np.zeros((3, 2, blk))
        cfr = np.zeros((3, 2, blk))
        weights = np.empty(max(n_chan, 1))
        lam = 0.0
        thr = thr0[b]
        rate_prev = _weighted(pr, pi, k_flat, off, end) if n_chan > 0 else 0.0
        count = 0
        step = 0
        for kbin in range(n_bins):
            rec = 0j
            sig_acc = 0j
            for j in range(n_sub):
                for t in range(3):
                    for n in range(nq):
                        cqs[t, 0, n] = cq[step, t, n].real
                        cqs[t, 1, n] = cq[step, t, n].imag
                    c = cr[step, t]
                    e = cf[step, t]
                    for k in range(blk):
                        crl[t, 0, k] = lad_r[k] * c.real
                        crl[t, 1, k] = lad_r[k] * c.imag
                        cfl[t, 0, k] = lad_f[k] * e.real
                        cfl[t, 1, k] = lad_f[k] * e.imag
                    for k in range(nf, blk):  # raising: conj of the lowering coefficient one level down
                        crr[t, 0, k] = crl[t, 0, k - nf]
                        crr[t, 1, k] = -crl[t, 1, k - nf]
                    for k in range(1, blk):
                        cfr[t, 0, k] = cfl[t, 0, k - 1]
                        cfr[t, 1, k] = -cfl[t, 1, k - 1]
                oq = om_q[step]
                orr = om_r[step]
                # RK4, ping-ponging the stage input between t1 and t2; the step ends in t2
                _stage(pr, pi, pr, pi, t1r, t1i, accr, acci, vr, vi, qr, qi, nq, blk, nf, cqs[0], crl[0], crr[0],
                       cfl[0], cfr[0], oq[0], orr[0], g, jc, hk, has_q, filt, on_filter, 0, h)
                _stage(t1r, t1i, pr, pi, t2r, t2i, accr, acci, vr, vi, qr, qi, nq, blk, nf, cqs[1], crl[1], crr[1],
                       cfl[1], cfr[1], oq[1], orr[1], g, jc, hk, has_q, filt, on_filter, 1, h)
                _stage(t2r, t2i, pr, pi, t1r, t1i, accr, acci, vr, vi, qr, qi, nq, blk, nf, cqs[1], crl[1], crr[1],
                       cfl[1], cfr[1], oq[1], orr[1], g, jc, hk, has_q, filt, on_filter, 2, h)
                a_start, _ = _lower(pr, pi, ar, ai, mcoef, stride, off, end)  # ar, ai are overwritten below
                _stage(t1r, t1i, pr, pi, t2r, t2i, accr, acci, vr, vi, qr, qi, nq, blk, nf, cqs[2], crl[2], crr[2],
                       cfl[2], cfr[2], oq[2], orr[2], g, jc, hk, has_q, filt, on_filter, 3, h)
                a_end, n_end = _lower(t2r, t2i, ar, ai, mcoef, stride, off, end)
                al = 0.5 * (a_end / n_end + a_start)
                nrm = normals[b, kbin, j]
                if hetero:
                    sig = s_re * al
                    dj = sig * h + sqh * (nrm[0] + 1j * nrm[1])
                    dv = s_re * np.conj(dj)
                else:
                    sig = 2.0 * (s_re * al.real - s_im * al.imag) + 0j
                    dj = sig.real * h + sqrt_h * nrm[0] + 0j
                    dv = s_mon * dj.real
                if s_un > 0.0:
                    dz = s_un * al * h + sqh * (nrm[col] + 1j * nrm[col + 1])
                    dv += s_un * np.conj(dz)
                m2 = 0.5 * (dv * dv - ito)
                norm = _kick(pr, pi, t2r, t2i, ar, ai, dv, m2, mcoef, stride, milstein, off, end)
                if n_lf > 0:
                    for n in range(nq):
                        qa, qb = e_q[step, n].real, e_q[step, n].imag
                        for m in range(nr):
                            ra, rb = e_r[step, m].real, e_r[step, m].imag
                            fr[n * nr + m] = qa * ra - qb * rb
                            fi[n * nr + m] = qa * rb + qb * ra
                    for k in range(d):
                        theta[k] = 0.0
                    for l in range(n_lf):
                        dw = sqrt_h * nrm[n_diff + l]
                        for k in range(d):
                            theta[k] += lw[l, k] * dw
                    norm = _lf_kick(pr, pi, fr, fi, v, vt, theta, xs, ys, nf, off)
                inv = 1.0 / np.sqrt(norm)
                for i in range(off, end):
                    pr[i] *= inv
                    pi[i] *= inv
                if n_chan > 0:
                    rate_new = _weighted(pr, pi, k_flat, off, end)
                    lam += 0.5 * h * (rate_prev + rate_new)
                    if lam >= thr:
                        total = 0.0
                        for c in range(n_chan):
                            total += _weighted(pr, pi, diags[c], off, end)
                            weights[c] = total
                        pick = 0
                        for c in range(n_chan):
                            if weights[c] < unis[b, kbin, j, 0] * weights[n_chan - 1]:
                                pick += 1
                        pick = min(pick, n_chan - 1)
                        _jump(pr, pi, t1r, t1i, chan_kind[pick], cqs[2], sr, sf, nq, nr, nf, off)
                        inv = 1.0 / np.sqrt(_norm2(t1r, t1i, off, end))
                        for i in range(off, end):
                            pr[i] = t1r[i] * inv
                            pi[i] = t1i[i] * inv
                        lam = 0.0
                        thr = -np.log1p(-unis[b, kbin, j, 1])
                        rate_prev = _weighted(pr, pi, k_flat, off, end)
                        count += 1
                    else:
                        rate_prev = rate_new
                rec += dj
                sig_acc += sig * h
                step += 1
            records[b, kbin] = rec
            signal[b, kbin] = sig_acc
        out = final[b].reshape(size)
        for i in range(size):
            out[i] = complex(pr[off + i], pi[off + i])
        jumps[b] = count
    return records, signal, final, jumps
