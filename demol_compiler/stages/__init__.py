"""Built-in passes. Each module is a plugin registered through the `demol_compiler.plugins`
entry-point group exactly like a third-party one (see pyproject.toml)."""
