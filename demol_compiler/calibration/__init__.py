"""Calibration layer: pulse parametrisations, stage cost functions, the
L-BFGS-B driver on jax gradients, and the calibration store. Pure functions of
(device, pulse parameters); nothing here knows about plugins or files other than its store."""
