"""Model layer: pydantic device spec, instruction and schedule IR, file formats.

Nothing in this layer imports jax."""
