# What a lab measures on the paper's device (Mishra et al. 2025, Table 1): dressed frequencies
# from spectroscopy, chi from the dispersive pull, T1 and T2 from the usual decay and Ramsey/echo
# fits, kappa_r from the resonator linewidth. `demol device fit docs/examples/measured_paper.yaml`
# solves for the bare model (Table 1); compile, calibrate and verify accept this file as it is.
# The values are the paper model's own spectrum (5 x 25, lab frame, no RWA), so the fit returns
# Table 1. T1 and T2 are what the lab measures: the decay of the dressed |e>, whose 1.15 us T1
# is mostly decay through the resonator: Purcell decay by kappa_r and transitions by its white
# dephasing (the intrinsic 1/(27 us) is the rest); the fit
# solves for the intrinsic rates. Units: GHz, ns, K.
name: measured_paper
bath_temperature: 0.05            # K (or residual_excited_population: the transmon's thermal P_e)
qubits:
  q0:
    measured:
      qubit_frequency: 7.86787750789872        # dressed f_ge (GHz)
      anharmonicity: -0.26103530487847415  # dressed f_ef - f_ge (GHz)
      resonator_frequency: 6.009638950520857  # dressed, qubit in g (GHz)
      chi: -0.0015273651149083634                   # (f_r|e - f_r|g) / 2 (GHz); or resonator_frequency_e
      t1: 1147.2856528316483   # transmon T1 (ns) as measured: dressed |e>, Purcell decay included
      t2: 2100.4516479350937   # transmon T2 (ns) as measured; or t2_star
      resonator_linewidth: 0.01         # kappa_r / 2pi (GHz); or resonator_t1 (ns)
      resonator_dephasing_rate: 0.02    # gamma_r / 2pi (GHz); optional, default 0
    transmon:
      levels: 5
    resonator:
      levels: 25
    lines:
      q0.xy:
        target: transmon
        sample_rate: 8.0
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 18.84955592153876
        granularity: 16
        min_length: 64
        precorrect_mixer: true
      q0.ro:
        target: resonator
        sample_rate: 8.0
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586
        granularity: 16
        min_length: 64
        precorrect_mixer: true
