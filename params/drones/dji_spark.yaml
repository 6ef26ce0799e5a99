# DJI Spark quadcopter. "estimate" marks every figure not taken from a source.
name: dji_spark
frame: quad
rotors: 4
blades: 2                      # DJI specification: 4730F quick-release propellers (2 blades)
mass_kg: 0.300                 # DJI specification: take-off weight 300 g
# Estimate: momentum-theory scaling T = C_T rho n^2 D^4 with C_T = 0.093 calibrated on the
# paper's DJI Mini 2; here D = 4.7 in = 0.119 m, T = m g / 4 = 0.74 N -> n = 180 rev/s
# (10800 rpm) -> BPF = 2 n = 360 Hz.
hover_bpf_hz: 360.0
bpf_range_hz: [215.0, 560.0]   # estimate: hover x 0.6 .. x 1.55
spl_1m_db: 78.0                # estimate: no published figure; Mini 2 size class, 20 % heavier
arm_m: 0.085                   # DJI specification: 170 mm diagonal, halved
# lambda_h from DJI's 50 km/h (13.9 m/s) Sport-mode top speed at an estimated 30 deg tilt:
# m g tan(30 deg) / 13.9^2 = 0.300 * 9.81 * 0.577 / 193 = 0.0088 N s^2/m^2.
drag_h_n_s2_m2: 0.0088
# lambda_v from DJI's 3 m/s maximum ascent at the estimated thrust-to-weight of 2.0:
# (2.0 - 1) m g / 3^2 = 0.327 N s^2/m^2 (an estimate).
drag_v_n_s2_m2: 0.327
# Estimate: four 12 g motor+prop masses at 0.085 m plus a 252 g body of 3.5 cm radius of
# gyration: 4 * 0.012 * 0.085^2 + 0.252 * 0.035^2 = 6.6e-4 kg m^2.
inertia_zz_kg_m2: 6.6e-4
torque_to_thrust_m: 0.012      # estimate: k_Q / k_T ~ 0.1 D (D = 0.119 m)
max_thrust_to_weight: 2.0      # estimate
sound:
  # Estimates: small fixed-pitch props at high rpm, harmonics strong up to the 3rd.
  harmonics_db: [0, -1, -3, -7, -10, -13, -16, -19, -22, -25]
  shaft_line_db: -13           # estimate
  broadband_db: -6             # estimate
  rpm_jitter: 0.004            # estimate
