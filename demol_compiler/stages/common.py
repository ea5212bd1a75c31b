"""Helpers the built-in stage passes share; public so third-party plugins can use them."""

from ..physics.sideband import effective_sideband_coupling, sideband_amplitude
from ..pulses.builders import EDGE_RISES, flat_top_tone

__all__ = ["EDGE_RISES", "flat_top_tone", "effective_sideband_coupling", "sideband_amplitude", "tau_r_window"]


def tau_r_window(ctx, multiple: float) -> float:
    """`multiple` x tau_r = 2 pi / kappa_r of the device (ns): the default stage windows, the
    paper's lengths in units of its tau_r = 100 ns, so that a slower or faster resonator gets
    windows of its own time scale (the sideband couplings are capped at a fraction of kappa_r)."""
    import math

    return round(multiple * 2.0 * math.pi / ctx.qubit.resonator.kappa, 9)
