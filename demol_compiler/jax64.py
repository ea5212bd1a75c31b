"""jax as this package uses it: 64-bit floats on.

Every module of demol-compiler that uses jax imports it from here (`from ..jax64 import jax,
jnp`), so jax_enable_x64 is set before the first array exists whichever module imports jax
first, and modules that do not use jax never import it."""

import jax
import jax.numpy as jnp

jax.config.update("jax_enable_x64", True)

__all__ = ["jax", "jnp"]
