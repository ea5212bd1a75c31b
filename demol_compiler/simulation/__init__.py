"""Lab-frame Lindblad simulator in JAX (float64; see docs/simulator.md).

Importing this package imports jax and enables 64-bit floats (jax_enable_x64)."""

import jax

jax.config.update("jax_enable_x64", True)

from .api import default_dt, fastest_frequency, simulate, trace_distance  # noqa: E402
from .drives import drives_from_schedule  # noqa: E402
from .evolve import evolve  # noqa: E402
from .initial import parse_initial  # noqa: E402
from .operators import DEFAULT_LEVELS, LindbladModel, build_model  # noqa: E402
from .result import SimulationResult  # noqa: E402

__all__ = [
    "DEFAULT_LEVELS",
    "LindbladModel",
    "SimulationResult",
    "build_model",
    "default_dt",
    "drives_from_schedule",
    "evolve",
    "fastest_frequency",
    "parse_initial",
    "simulate",
    "trace_distance",
]
