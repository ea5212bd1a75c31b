"""Lab-frame Lindblad simulator (float64; see docs/simulator.md): jax as the reference and the
differentiable/GPU path, fused numba kernels as the fast CPU path (`backends`).

Importing this package, or its numpy-only modules (`operators`, `initial`, `backends`,
`tableau`, `result`), does not import jax; the names below load their modules on first use,
and every module that uses jax gets it with 64-bit floats on (`demol_compiler.jax64`)."""

_EXPORTS = {
    "DEFAULT_LEVELS": "operators",
    "LindbladModel": "operators",
    "build_model": "operators",
    "SimulationResult": "result",
    "default_dt": "api",
    "fastest_frequency": "api",
    "simulate": "api",
    "trace_distance": "api",
    "drives_from_schedule": "drives",
    "evolve": "evolve",
    "parse_initial": "initial",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
