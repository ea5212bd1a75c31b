# A test chip (our own): the paper device with a 20 % weaker transmon-resonator coupling
# (g/2pi = 104 MHz), so the sideband couplings are capped by the strongest converged tone, not by
# kappa_r (a slower Stage II). Units: GHz, ns, K, rad/ns.
name: chip_weak_coupling
bath_temperature: 0.05
qubits:
  q0:
    transmon:
      levels: 5
      frequency: 7.86
      anharmonicity: -0.264
      decay_rate: 3.7037037037037037e-05
      dephasing_rate: 2.564102564102564e-05
    resonator:
      levels: 25
      frequency: 6.02
      decay_rate: 0.01
      dephasing_rate: 0.02
    coupling: 0.104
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
      q0.ro:
        target: resonator
        sample_rate: 8.0
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586
        granularity: 16
        min_length: 64
