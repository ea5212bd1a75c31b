"""End-to-end verification of a schedule (`demol verify`): lab-frame simulation of the
sampled schedule, per-stage figures of merit, SME readout, figures and an HTML report."""
