# DJI Mavic 2 Pro quadcopter. "estimate" marks every figure not taken from a source.
name: dji_mavic2
frame: quad
rotors: 4
blades: 2                      # DJI specification: 8743F low-noise quick-release propellers (2 blades)
mass_kg: 0.907                 # DJI specification: Mavic 2 Pro take-off weight 907 g
# Estimate: momentum-theory scaling T = C_T rho n^2 D^4 with C_T = 0.093 calibrated on the
# paper's DJI Mini 2 (164 Hz shaft rate, 4.7 in props, 249 g); here D = 8.7 in = 0.221 m,
# T = m g / 4 = 2.22 N -> n = 91.3 rev/s (5480 rpm) -> BPF = 2 n = 183 Hz.
hover_bpf_hz: 183.0
bpf_range_hz: [110.0, 300.0]   # estimate: search band, hover x 0.6 .. x 1.64 (as the Mini 2 profile)
spl_1m_db: 78.0                # estimate: no published figure; between the Mini 2 (77 dB) and Phantom 4
arm_m: 0.177                   # DJI specification: 354 mm diagonal wheelbase, halved
# lambda_h from DJI's 72 km/h (20 m/s) S-mode top speed at an estimated 35 deg maximum tilt:
# m g tan(35 deg) / 20^2 = 0.907 * 9.81 * 0.700 / 400 = 0.0156 N s^2/m^2.
drag_h_n_s2_m2: 0.0156
# lambda_v from DJI's 5 m/s S-mode ascent at the estimated thrust-to-weight of 2.0:
# (2.0 - 1) m g / 5^2 = 0.356 N s^2/m^2 (an estimate: rotor inflow dominates).
drag_v_n_s2_m2: 0.356
# Estimate: four 30 g motor+prop masses at 0.177 m plus a 787 g body of 6 cm radius of
# gyration: 4 * 0.030 * 0.177^2 + 0.787 * 0.06^2 = 6.6e-3 kg m^2.
inertia_zz_kg_m2: 6.6e-3
# Estimate: k_Q / k_T ~ 0.1 D for two-blade props (the Mini 2 profile's 0.012 m at D = 0.12 m).
torque_to_thrust_m: 0.022
max_thrust_to_weight: 2.0      # estimate for a folding camera quadcopter
sound:
  # Estimates: the low-noise 8743F props roll off their harmonics faster than the Mini 2's.
  harmonics_db: [0, -3, -6, -9, -12, -15, -18, -21, -24, -27]
  shaft_line_db: -16           # estimate
  broadband_db: -5             # estimate
  rpm_jitter: 0.003            # estimate (ESC speed control, as the Mini 2)
