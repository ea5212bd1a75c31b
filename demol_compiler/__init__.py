"""demol-compiler: compile a transmon demolition measurement into AWG-ready schedules.

    import demol_compiler as demol
    device = demol.load_device("paper")                      # a built-in name or a YAML/JSON spec
    schedule = demol.compile_schedule(device, demol.DemolitionMeasure(qubit="q0"))
    demol.save_schedule(schedule, "s.h5")                   # .h5 or .json, written atomically
    again = demol.load_schedule("s.h5")

This facade, `demol_compiler.schedule` (the file format and its IR) and `demol_compiler.plugin`
(for pass authors) are the public API; other modules are private by convention. Importing the
package is cheap: the facade's names load on first use, and none of them pulls in jax.
"""

__version__ = "0.1.0"

_FACADE = {
    "compile_schedule": "demol_compiler.pipeline.compiler",
    "load_device": "demol_compiler.model.device",
    "DemolitionMeasure": "demol_compiler.model.instruction",
    "load_schedule": "demol_compiler.model.schedule_file",
    "save_schedule": "demol_compiler.model.schedule_file",
}

__all__ = ["__version__", *_FACADE]


def __getattr__(name: str):
    if name in _FACADE:
        import importlib

        value = getattr(importlib.import_module(_FACADE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'demol_compiler' has no attribute {name!r}")
