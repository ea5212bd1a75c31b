"""Multiplexed tones (Eq. 5) with DRAG, evaluated analytically from pulse parameters.

A tone in block-local time tau = t - start, with envelope E and angular carrier w = 2 pi f:
    Omega(t) = E(tau) cos(w tau + phi) + drag * E'(tau) sin(w tau + phi)
             = Re[c(tau) e^{i w tau}],  c(tau) = (E(tau) - i drag E'(tau)) e^{i phi}.
Packed form (one row per tone, for jax): PACKED_FIELDS below.
"""

from __future__ import annotations

from types import ModuleType
from typing import Iterable

import numpy as np

from ..conventions import TWO_PI
from ..model.schedule import PulseEvent, TimedSchedule
from .envelopes import flat_top_erf, flat_top_erf_derivative

__all__ = [
    "PACKED_FIELDS",
    "pack_pulses",
    "pulses_for_line",
    "complex_envelope",
    "drive_from_packed",
    "baseband_from_packed",
]

#: Columns of a packed tone row. Times in ns, amplitude in rad/ns, omega in rad/ns.
PACKED_FIELDS = ("start", "duration", "amplitude", "t0", "t1", "t_rise", "omega", "phase", "drag")


def pulses_for_line(schedule: TimedSchedule, line: str) -> list[tuple[float, float, PulseEvent]]:
    """(block start, block duration, pulse) of every pulse on `line`, in block order."""
    return [(b.start, b.duration, p) for b in schedule.blocks for p in b.pulses if p.line == line]


def pack_pulses(items: Iterable[tuple[float, float, PulseEvent]]) -> np.ndarray:
    """Pack (start, duration, pulse) tuples into an (n, 9) float64 array (PACKED_FIELDS)."""
    rows = [
        (
            start,
            duration,
            p.envelope.amplitude,
            p.envelope.t0,
            p.envelope.t1,
            p.envelope.t_rise,
            TWO_PI * p.frequency,
            p.phase,
            p.drag,
        )
        for start, duration, p in items
    ]
    return np.asarray(rows, dtype=np.float64).reshape(-1, len(PACKED_FIELDS))


def complex_envelope(tau, amplitude, t0, t1, t_rise, phase, drag, xp: ModuleType = np):
    """c(tau) = (E - i drag E') e^{i phi} (rad/ns)."""
    env = flat_top_erf(tau, amplitude, t0, t1, t_rise, xp=xp)
    denv = flat_top_erf_derivative(tau, amplitude, t0, t1, t_rise, xp=xp)
    return (env - 1j * drag * denv) * xp.exp(1j * phase)


def _columns(packed, xp):
    cols = [packed[:, k][:, None] for k in range(len(PACKED_FIELDS))]
    return cols


def drive_from_packed(t, packed, xp: ModuleType = np):
    """Real lab-frame drive Omega(t) (rad/ns) of packed tones at times t (ns), any shape.
    Each tone is gated to its block window start <= t < start + duration."""
    t = xp.asarray(t)
    flat = xp.reshape(t, (1, -1))
    start, duration, amp, t0, t1, t_rise, omega, phase, drag = _columns(packed, xp)
    tau = flat - start
    inside = (tau >= 0.0) & (tau < duration)
    env = flat_top_erf(tau, amp, t0, t1, t_rise, xp=xp)
    denv = flat_top_erf_derivative(tau, amp, t0, t1, t_rise, xp=xp)
    arg = omega * tau + phase
    value = env * xp.cos(arg) + drag * denv * xp.sin(arg)
    total = xp.sum(xp.where(inside, value, 0.0), axis=0)
    return xp.reshape(total, t.shape)


def baseband_from_packed(t, packed, lo_omega: float, xp: ModuleType = np):
    """Complex baseband b(t) with Omega(t) = Re[b(t) e^{i w_LO t}] (rad/ns), t in ns.
    b(t) = sum_n c_n(tau) e^{i w_n tau} e^{-i w_LO t}."""
    t = xp.asarray(t)
    flat = xp.reshape(t, (1, -1))
    start, duration, amp, t0, t1, t_rise, omega, phase, drag = _columns(packed, xp)
    tau = flat - start
    inside = (tau >= 0.0) & (tau < duration)
    c = complex_envelope(tau, amp, t0, t1, t_rise, phase, drag, xp=xp)
    b = c * xp.exp(1j * (omega * tau - lo_omega * flat))
    total = xp.sum(xp.where(inside, b, 0.0), axis=0)
    return xp.reshape(total, t.shape)
