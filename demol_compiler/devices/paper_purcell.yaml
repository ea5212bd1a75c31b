# Table 1 of Mishra, Wilhelm, Machnes (2025) on a chip as built: the same transmon, resonator,
# coupling and bath, with a bandpass Purcell filter between the resonator and its feedline.
# The filter sits at the midpoint of the dressed resonator frequencies for g and e (6.008112
# GHz). Its linewidth, kappa_f/2pi = 60 MHz, is our choice inside the 30-100 MHz range that
# individual-filter chips use (Heinsoo et al., PR Applied 10, 034040 (2018); Sete, Martinis,
# Korotkov, PRA 92, 012325 (2015) for the theory). J/2pi = 11.2386 MHz makes the dressed
# resonator linewidth, from the non-Hermitian model (physics/linewidths.py), 10.0 MHz (mean
# of g and e; 10.018 / 9.982 MHz), Table 1's kappa_r/2pi; the weak-coupling 4 J^2 / kappa_f
# would give 8.4 MHz. The resonator has no internal loss; its dephasing keeps Table 1's rate as
# low-frequency noise (dressed basis, no transitions). The transmon keeps Table 1's rates, so
# its T1 is 4.31 us (the paper's two-mode model: 1.81 us, most of it Purcell decay through the
# bare kappa_r). The readout line drives the filter. Units: GHz, ns, K, rad/ns.
name: paper_purcell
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
      decay_rate: 0.0       # internal loss; the linewidth comes through the filter
      dephasing_rate: 0.02  # 1/(50 ns)
      noise: low_frequency
    coupling: 0.13
    purcell_filter:
      levels: 4
      frequency: 6.008112
      decay_rate: 0.06
      coupling: 0.0112386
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
        target: filter
        sample_rate: 8.0
        lo_frequency: 7.75
        if_bandwidth: 4.0
        dac_bits: 14
        full_scale: 6.283185307179586   # 2pi x 1 GHz
        granularity: 16
        min_length: 64
