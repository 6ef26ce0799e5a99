# A 7-inch long-range quadcopter (two-blade 7x4 props, 6S): ABSENT from params/drones, used to
# test the "unknown" answer. Every figure is an estimate for a typical build. Its BPF sits in
# the gap between the Phantom 4 (193 Hz) and the Mini 2 (328 Hz), 12 % below the Mini 2.
name: generic_7inch
frame: quad
rotors: 4
blades: 2                      # estimate
mass_kg: 0.95                  # estimate: frame, 6S 1800 mAh, GPS and HD camera
# Estimate: momentum scaling (C_T = 0.093, D = 0.178 m, T = 2.33 N) -> n = 144 rev/s -> 288 Hz.
hover_bpf_hz: 288.0
bpf_range_hz: [170.0, 560.0]   # estimate
spl_1m_db: 84.0                # estimate
arm_m: 0.150                   # estimate: 300 mm wheelbase, halved
drag_h_n_s2_m2: 0.0160         # estimate: 30 m/s at 55 deg tilt
drag_v_n_s2_m2: 0.090          # estimate
inertia_zz_kg_m2: 6.0e-3       # estimate
torque_to_thrust_m: 0.018      # estimate: 0.1 D
max_thrust_to_weight: 4.0      # estimate
sound:
  harmonics_db: [0, -3, -6, -9, -12, -15, -18, -21]   # estimate
  shaft_line_db: -14           # estimate
  broadband_db: -4             # estimate
  rpm_jitter: 0.005            # estimate
