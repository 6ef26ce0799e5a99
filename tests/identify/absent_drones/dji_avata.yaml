# DJI Avata cinewhoop: a drone ABSENT from params/drones, used to test the "unknown" answer.
# Figures: DJI specification where stated; the rest are estimates.
name: dji_avata
frame: quad
rotors: 4
blades: 3                      # DJI specification: 2.9-inch three-blade ducted propellers
mass_kg: 0.410                 # DJI specification: take-off weight about 410 g
# Estimate: momentum scaling (tri-blade C_T = 1.35 x 0.093, D = 0.074 m, T = 1.0 N)
# -> n = 470 rev/s -> BPF = 3 n = 1410 Hz (ducts raise thrust a little; ignored).
hover_bpf_hz: 1410.0
bpf_range_hz: [850.0, 2300.0]  # estimate
spl_1m_db: 82.0                # estimate
arm_m: 0.060                   # estimate: 120 mm diagonal, halved
drag_h_n_s2_m2: 0.0090         # estimate: 27 m/s at 45 deg tilt
drag_v_n_s2_m2: 0.160          # estimate: 6 m/s climb at thrust-to-weight 2.4
inertia_zz_kg_m2: 1.0e-3       # estimate
torque_to_thrust_m: 0.009      # estimate: 0.12 D
max_thrust_to_weight: 2.4      # estimate
sound:
  harmonics_db: [0, -3, -6, -9, -12, -15]   # estimate
  shaft_line_db: -15           # estimate
  broadband_db: -3             # estimate: ducted props, strong broadband
  rpm_jitter: 0.005            # estimate
