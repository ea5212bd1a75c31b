"""Lab-frame Lindblad simulator (float64; see docs/simulator.md): jax as the reference and the
differentiable/GPU path, fused numba kernels as the fast CPU path (`backends`). The model it
solves (Hamiltonian, dissipators, frames) is `demol_compiler.physics.operators`.

Importing this package, or its numpy-only modules (`initial`, `backends`,
`tableau`, `result`), does not import jax; the names below load their modules on first use,
and every module that uses jax gets it with 64-bit floats on (`demol_compiler.jax64`)."""

_EXPORTS = {
    "DEFAULT_LEVELS": "..physics.operators",
    "LindbladModel": "..physics.operators",
    "build_model": "..physics.operators",
    "SimulationResult": ".result",
    "default_dt": ".api",
    "fastest_frequency": ".api",
    "simulate": ".api",
    "trace_distance": ".api",
    "drives_from_schedule": ".drives",
    "evolve": ".evolve",
    "parse_initial": ".initial",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
