# DJI Phantom 4 quadcopter. "estimate" marks every figure not taken from a source.
name: dji_phantom4
frame: quad
rotors: 4
blades: 2                      # DJI specification: 9450 quick-release propellers (2 blades)
mass_kg: 1.380                 # DJI specification: take-off weight 1380 g
# Estimate: momentum-theory scaling T = C_T rho n^2 D^4 with C_T = 0.093 calibrated on the
# paper's DJI Mini 2; here D = 9.4 in = 0.239 m, T = m g / 4 = 3.38 N -> n = 96.3 rev/s
# (5780 rpm) -> BPF = 2 n = 193 Hz.
hover_bpf_hz: 193.0
bpf_range_hz: [115.0, 300.0]   # estimate: search band, hover x 0.6 .. x 1.55
spl_1m_db: 80.0                # estimate: no published figure; heavier than the Mavic 2, older props
arm_m: 0.175                   # DJI specification: 350 mm diagonal size (propellers excluded), halved
# lambda_h from DJI's 20 m/s S-mode top speed at an estimated 35 deg maximum tilt:
# m g tan(35 deg) / 20^2 = 1.38 * 9.81 * 0.700 / 400 = 0.0237 N s^2/m^2.
drag_h_n_s2_m2: 0.0237
# lambda_v from DJI's 6 m/s S-mode ascent at the estimated thrust-to-weight of 2.0:
# (2.0 - 1) m g / 6^2 = 0.376 N s^2/m^2 (an estimate).
drag_v_n_s2_m2: 0.376
# Estimate: four 50 g motor+prop masses at 0.175 m plus a 1.18 kg body of 7 cm radius of
# gyration: 4 * 0.050 * 0.175^2 + 1.18 * 0.07^2 = 1.19e-2 kg m^2.
inertia_zz_kg_m2: 1.19e-2
torque_to_thrust_m: 0.024      # estimate: k_Q / k_T ~ 0.1 D (D = 0.239 m)
max_thrust_to_weight: 2.0      # estimate
sound:
  # Estimates: rigid 9450 props, a strong second harmonic, slow roll-off.
  harmonics_db: [0, -1, -4, -6, -8, -10, -12, -14, -16, -18]
  shaft_line_db: -12           # estimate
  broadband_db: -3             # estimate
  rpm_jitter: 0.004            # estimate
