# A heavy-lift flat octocopter of the DJI S1000 class (15-inch props, 6S). Figures from DJI's
# S1000 specification where given; every other figure is an estimate.
name: generic_octocopter
frame: octo
rotors: 8
blades: 2                      # DJI S1000 specification: 1552 folding propellers (2 blades)
mass_kg: 9.0                   # estimate within DJI's S1000 specification (6.0-11.0 kg take-off weight)
# Estimate: momentum-theory scaling from the Mini 2 (C_T = 0.093), D = 15.2 in = 0.386 m,
# T = m g / 8 = 11.0 N -> n = 66.7 rev/s (4000 rpm) -> BPF = 2 n = 133 Hz.
hover_bpf_hz: 133.0
bpf_range_hz: [80.0, 200.0]    # estimate: hover x 0.6 .. x 1.5
spl_1m_db: 88.0                # estimate
arm_m: 0.5225                  # DJI S1000 specification: 1045 mm diagonal wheelbase, halved
# lambda_h, an estimate: about 18 m/s at 25 deg tilt: 9.0 * 9.81 * 0.466 / 324 = 0.127.
drag_h_n_s2_m2: 0.127
# lambda_v, an estimate: about 5 m/s climb at thrust-to-weight 1.8: 0.8 * 88.3 / 25 = 2.82.
drag_v_n_s2_m2: 2.82
# Estimate: eight 250 g motor+prop+arm masses at 0.5225 m plus a 7 kg body and payload of
# 12 cm radius of gyration: 8 * 0.25 * 0.5225^2 + 7.0 * 0.12^2 = 0.65 kg m^2.
inertia_zz_kg_m2: 0.65
torque_to_thrust_m: 0.039      # estimate: k_Q / k_T ~ 0.1 D (D = 0.386 m)
max_thrust_to_weight: 1.8      # estimate: heavy-lift frames fly with a small margin
sound:
  # Estimates: large slow carbon props; a low, rich harmonic series.
  harmonics_db: [0, -2, -5, -8, -10, -13, -15, -18, -20, -23]
  shaft_line_db: -10           # estimate: folding props are harder to balance
  broadband_db: -4             # estimate
  rpm_jitter: 0.004            # estimate
