# A generic Y6 coaxial hexacopter (three arms, two rotors each, 11-inch props, 4S). Every
# figure is an estimate for a typical build unless a source is given.
name: generic_y6
frame: y6
rotors: 6
blades: 2                      # estimate: 11-inch two-blade propellers
mass_kg: 2.0                   # estimate
# Estimate: momentum-theory scaling from the Mini 2 (C_T = 0.093), D = 0.279 m,
# T = m g / 6 = 3.27 N -> n = 69.5 rev/s -> BPF 139 Hz for an isolated rotor; the lower rotor
# of each coaxial pair works in the upper one's wake and turns faster: about +8 % on average.
hover_bpf_hz: 150.0
bpf_range_hz: [90.0, 225.0]    # estimate: hover x 0.6 .. x 1.5
spl_1m_db: 84.0                # estimate: coaxial pairs are louder than a flat frame of the same mass
arm_m: 0.30                    # estimate: 600 mm rotor circle, halved
# lambda_h, an estimate: about 15 m/s at 30 deg tilt: 2.0 * 9.81 * 0.577 / 225 = 0.0503.
drag_h_n_s2_m2: 0.0503
# lambda_v, an estimate: about 5 m/s climb at thrust-to-weight 1.8: 0.8 * 19.6 / 25 = 0.628.
drag_v_n_s2_m2: 0.628
# Estimate: six 90 g motor+prop masses at 0.30 m plus a 1.46 kg body of 8 cm radius of
# gyration: 6 * 0.090 * 0.30^2 + 1.46 * 0.08^2 = 5.8e-2 kg m^2.
inertia_zz_kg_m2: 5.8e-2
torque_to_thrust_m: 0.028      # estimate: k_Q / k_T ~ 0.1 D (D = 0.279 m)
max_thrust_to_weight: 1.8      # estimate: coaxial losses
sound:
  # Estimates: coaxial rotor-rotor interaction strengthens the higher harmonics.
  harmonics_db: [0, -1, -3, -5, -7, -9, -11, -13, -15, -17]
  shaft_line_db: -12           # estimate
  broadband_db: -3             # estimate
  rpm_jitter: 0.005            # estimate
