# A starting point for your own chip: `demol device template > my_chip.yaml`, then replace
# the physics with your measured values (or fit them: `demol device fit`, docs/user-guide.md).
# The physics is the paper device's (Table 1 of Mishra, Wilhelm, Machnes 2025). What a typical
# chip needs beyond it is in the lines: the transmon line has two channels (instrument
# outputs), because the stages drive it far apart -- the f0->g1 sideband at 2 f_q + alpha - f_r,
# the ef shelving and reset tones near f_q, and Stage I's conditional-displacement tone at the
# resonator frequency -- which one IF band covers only on some chips (the resonator above the
# qubit spans more than 4 GHz). Each channel plays the tones its band covers and its LO is left
# free (docs/instruments.md). A chip with a Purcell filter: see `demol device paper_purcell`.
# Units: GHz, ns, K, rad/ns.
name: template
bath_temperature: 0.05
qubits:
  q0:
    transmon:
      levels: 5
      frequency: 7.86
      anharmonicity: -0.264
      decay_rate: 3.7037037037037037e-05   # 1/(27 us)
      dephasing_rate: 2.5641025641025641e-05  # 1/(39 us)
    resonator:
      levels: 25
      frequency: 6.02
      decay_rate: 0.01      # 1/(100 ns)
      dephasing_rate: 0.02  # 1/(50 ns)
    coupling: 0.13
    lines:
      q0.xy:
        target: transmon
        sample_rate: 8.0
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 18.84955592153876   # 2pi x 3 GHz
        granularity: 16
        min_length: 64
        channels:
          xy_low: {sample_rate: 8.0, if_bandwidth: 4.0}
          xy_high: {sample_rate: 8.0, if_bandwidth: 4.0}
      q0.ro:
        target: resonator
        sample_rate: 8.0
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586   # 2pi x 1 GHz
        granularity: 16
        min_length: 64
