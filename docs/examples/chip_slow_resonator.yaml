# A test chip (our own): the paper device with a slower resonator, kappa_r/2pi = 8 MHz, so its
# unconstrained windows take 10 tau_r = 1250 ns; the duration budget re-plans them into 1 us
# (calibration.budget, docs/calibration.md). Units: GHz, ns, K, rad/ns.
name: chip_slow_resonator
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
      decay_rate: 0.008
      dephasing_rate: 0.02
    coupling: 0.13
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
