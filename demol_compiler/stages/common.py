"""Helpers the built-in stage passes share; public so third-party plugins can use them."""

from ..physics.sideband import effective_sideband_coupling, sideband_amplitude
from ..pulses.builders import EDGE_RISES, flat_top_tone

__all__ = ["EDGE_RISES", "flat_top_tone", "effective_sideband_coupling", "sideband_amplitude"]
