"""Pulse library and sampling: envelopes (flat-top erf, DRAG), multiplexed tones,
I/Q sampling against an LO, legalisation, and the inverse reconstruction rule.

Functions take an array module `xp` (numpy by default, `jax.numpy` for differentiable use)."""
