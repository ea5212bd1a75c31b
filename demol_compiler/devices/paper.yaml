# The device of Mishra, Wilhelm, Machnes, "Demolition measurement protocol for transmon
# qubits" (2025), Table 1, taken literally: rates are kappa/2pi and gamma/2pi in GHz, e.g.
# kappa_r/2pi = 1/(100 ns) = 0.01 GHz. The drive-line (AWG) section is not in the paper; it
# is our choice of a direct-IQ AWG whose IF band covers every tone the stages use (6.0 GHz
# readout to 9.47 GHz f0->g1 sideband). Units: GHz, ns, K, rad/ns.
name: paper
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
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 18.84955592153876   # 2pi x 3 GHz
        granularity: 16
        min_length: 64
      q0.ro:
        target: resonator
        sample_rate: 8.0
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586   # 2pi x 1 GHz
        granularity: 16
        min_length: 64
