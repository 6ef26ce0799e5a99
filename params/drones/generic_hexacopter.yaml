# A generic F550-class hexacopter (flat hex, 10-inch two-blade props, 4S). Every figure is an
# estimate for a typical build unless a source is given.
name: generic_hexacopter
frame: hex
rotors: 6
blades: 2                      # estimate: 1045 two-blade propellers, the usual F550 choice
mass_kg: 1.80                  # estimate within DJI's F550 specification (1.2-2.4 kg take-off weight)
# Estimate: momentum-theory scaling from the Mini 2 (C_T = 0.093), D = 0.254 m,
# T = m g / 6 = 2.94 N -> n = 79.5 rev/s (4770 rpm) -> BPF = 2 n = 159 Hz.
hover_bpf_hz: 159.0
bpf_range_hz: [95.0, 240.0]    # estimate: hover x 0.6 .. x 1.5
spl_1m_db: 82.0                # estimate
arm_m: 0.275                   # DJI F550 specification: 550 mm diagonal wheelbase, halved
# lambda_h, an estimate: about 15 m/s at 30 deg tilt: 1.8 * 9.81 * 0.577 / 225 = 0.0453.
drag_h_n_s2_m2: 0.0453
# lambda_v, an estimate: about 5 m/s climb at thrust-to-weight 2: 17.7 / 25 = 0.706.
drag_v_n_s2_m2: 0.706
# Estimate: six 90 g motor+prop masses at 0.275 m plus a 1.26 kg body of 8 cm radius of
# gyration: 6 * 0.090 * 0.275^2 + 1.26 * 0.08^2 = 4.9e-2 kg m^2.
inertia_zz_kg_m2: 4.9e-2
torque_to_thrust_m: 0.025      # estimate: k_Q / k_T ~ 0.1 D (D = 0.254 m)
max_thrust_to_weight: 2.0      # estimate
sound:
  # Estimates: large slow props, energy concentrated in the first harmonics.
  harmonics_db: [0, -4, -8, -11, -14, -17, -20, -23, -26, -29]
  shaft_line_db: -12           # estimate: less well balanced hobby props
  broadband_db: -6             # estimate
  rpm_jitter: 0.005            # estimate
