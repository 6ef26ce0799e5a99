# A generic 5-inch FPV racing/freestyle quadcopter (6S, tri-blade props). Every figure is an
# estimate for a typical build unless a source is given.
name: generic_5inch
frame: quad
rotors: 4
blades: 3                      # estimate: the common 5x4.3x3 tri-blade propeller
mass_kg: 0.650                 # estimate: 6S freestyle build with battery, 550-750 g
# Estimate: momentum-theory scaling with a tri-blade C_T = 1.35 x the Mini 2's 0.093,
# D = 0.127 m, T = m g / 4 = 1.59 N -> n = 201 rev/s (12100 rpm) -> BPF = 3 n = 605 Hz.
hover_bpf_hz: 605.0
bpf_range_hz: [350.0, 1450.0]  # estimate: hover x 0.58 .. x 2.4 (sqrt of thrust-to-weight 6)
spl_1m_db: 86.0                # estimate
arm_m: 0.110                   # estimate: 220 mm wheelbase frame, halved
# lambda_h, an estimate: about 30 m/s at 60 deg tilt: 0.65 * 9.81 * 1.73 / 900 = 0.0123.
drag_h_n_s2_m2: 0.0123
# lambda_v, an estimate: about 25 m/s climb at thrust-to-weight 6: 5 * 6.38 / 625 = 0.051.
drag_v_n_s2_m2: 0.051
# Estimate: four 45 g motor+prop masses at 0.11 m plus a 470 g body of 4 cm radius of
# gyration: 4 * 0.045 * 0.11^2 + 0.47 * 0.04^2 = 2.9e-3 kg m^2.
inertia_zz_kg_m2: 2.9e-3
torque_to_thrust_m: 0.015      # estimate: k_Q / k_T ~ 0.12 D for tri-blade props (D = 0.127 m)
max_thrust_to_weight: 6.0      # estimate: 5-8 for freestyle builds
sound:
  # Estimates: tri-blade props and brushless outrunners at high rpm, bright and broadband.
  harmonics_db: [0, -2, -4, -6, -8, -10, -12, -14, -16, -18]
  shaft_line_db: -18           # estimate
  broadband_db: -2             # estimate
  rpm_jitter: 0.006            # estimate: aggressive PID loop
