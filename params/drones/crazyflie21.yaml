# Bitcraze Crazyflie 2.1 nano quadcopter. "estimate" marks every figure not taken from a source.
name: crazyflie21
frame: quad
rotors: 4
blades: 2                      # Bitcraze specification: 45 mm two-blade propellers
mass_kg: 0.027                 # Bitcraze specification: 27 g take-off weight
# Estimate: shared/data/crazyflie_propellers has a BPF of about 650 Hz at thrust command
# 40000 and 815 Hz at 64000; momentum-theory scaling from the Mini 2 (C_T = 0.093,
# D = 0.046 m, T = m g / 4 = 0.066 N) gives 728 Hz. Hover taken between the two.
hover_bpf_hz: 700.0
bpf_range_hz: [450.0, 1000.0]  # estimate: covers the shared recordings (650-815 Hz) with margin
spl_1m_db: 65.0                # estimate: no published figure
arm_m: 0.046                   # Bitcraze specification: 92 mm motor-to-motor diagonal, halved
# lambda_h, an estimate: about 3 m/s at 20 deg tilt: 0.027 * 9.81 * 0.364 / 3^2 = 0.0107.
drag_h_n_s2_m2: 0.0107
# lambda_v, an estimate: about 2 m/s climb at thrust-to-weight 2.0: 0.265 / 2^2 = 0.066.
drag_v_n_s2_m2: 0.066
# Foerster 2015, "System Identification of the Crazyflie 2.0 Nano Quadrocopter" (ETH Zurich
# BSc thesis): I_zz = 2.173e-5 kg m^2, measured on a Crazyflie 2.0 (same frame and motors).
inertia_zz_kg_m2: 2.173e-5
torque_to_thrust_m: 0.00596    # Foerster 2015: torque-to-thrust ratio 0.005964552 m
max_thrust_to_weight: 2.1      # estimate: Bitcraze's 15 g recommended payload on 27 g, plus margin
sound:
  # shared/data/crazyflie_propellers: a strong line at half the BPF (the shaft rate, the
  # DESIGN.md octave trap) and an rpm wander of 1-2 % within a 5 s clip. Harmonic levels
  # are estimates.
  harmonics_db: [0, -4, -7, -10, -13, -16, -19, -22]
  shaft_line_db: -6
  broadband_db: -8             # estimate: brushed coreless motors add a high whine, little broadband
  rpm_jitter: 0.01
