# A 65 mm 1S "tiny whoop" (ducted 31 mm four-blade props): ABSENT from params/drones, used to
# test the "unknown" answer. Every figure is an estimate for a typical build.
name: tiny_whoop
frame: quad
rotors: 4
blades: 4                      # estimate: the common 31 mm four-blade whoop prop
mass_kg: 0.032                 # estimate: 22 g frame + 1S 300 mAh battery
# Estimate: momentum scaling (four-blade C_T = 1.6 x 0.093, D = 0.031 m, T = 0.078 N)
# -> n = 690 rev/s -> BPF = 4 n = 2760 Hz.
hover_bpf_hz: 2760.0
bpf_range_hz: [1700.0, 3990.0] # estimate (top capped below the identifier's 4 kHz band edge)
spl_1m_db: 68.0                # estimate
arm_m: 0.033                   # estimate: 65 mm wheelbase, halved
drag_h_n_s2_m2: 0.0060         # estimate
drag_v_n_s2_m2: 0.050          # estimate
inertia_zz_kg_m2: 1.5e-5       # estimate
torque_to_thrust_m: 0.004      # estimate
max_thrust_to_weight: 2.5      # estimate
sound:
  harmonics_db: [0, -4, -8, -12]  # estimate
  shaft_line_db: -12           # estimate
  broadband_db: -4             # estimate
  rpm_jitter: 0.008            # estimate
