"""demol-compiler: compile a transmon demolition measurement into AWG-ready schedules.

Importing this package is cheap: it pulls in neither jax nor h5py. The heavy layers
(`demol_compiler.simulation`, `demol_compiler.pulses`) import jax on first use.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
