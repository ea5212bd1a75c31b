# A test chip (our own): the resonator above the qubit (f_q 4.9 GHz, f_r 6.9 GHz, g/2pi 140 MHz).
# The f0->g1 sideband then sits at 2.6 GHz and Stage I's conditional-displacement tone at 6.9 GHz:
# 4.3 GHz apart, more than one 4 GHz IF band, so the transmon line has two channels as in
# `demol device template`. Units: GHz, ns, K, rad/ns.
name: chip_resonator_above
bath_temperature: 0.05
qubits:
  q0:
    transmon:
      levels: 5
      frequency: 4.9
      anharmonicity: -0.264
      decay_rate: 3.7037037037037037e-05
      dephasing_rate: 2.564102564102564e-05
    resonator:
      levels: 25
      frequency: 6.9
      decay_rate: 0.01
      dephasing_rate: 0.02
    coupling: 0.14
    lines:
      q0.xy:
        target: transmon
        sample_rate: 8.0
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 18.84955592153876
        granularity: 16
        min_length: 64
        channels:
          xy_low:
            sample_rate: 8.0
            if_bandwidth: 4.0
          xy_high:
            sample_rate: 8.0
            if_bandwidth: 4.0
      q0.ro:
        target: resonator
        sample_rate: 8.0
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586
        granularity: 16
        min_length: 64
