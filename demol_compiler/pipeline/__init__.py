"""Pass pipeline: hookspecs, plugin discovery, pass ordering, compile context, provenance."""
