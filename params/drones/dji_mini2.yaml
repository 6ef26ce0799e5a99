# DJI Mini 2 quadcopter: the paper's test drone (Sec. 6.1).
name: dji_mini2
frame: quad
rotors: 4
blades: 2                      # paper Sec. 6.1: "each propeller is equipped with two blades"
mass_kg: 0.249                 # paper Sec. 6.1 and DJI's specification (249 g take-off weight)
hover_bpf_hz: 328.0            # paper Sec. 6.1: motors at 164 Hz in hover, two blades
bpf_range_hz: [200.0, 520.0]   # estimate: search band for the BPF, hover x 0.6 .. x 1.6
spl_1m_db: 77.0                # paper Sec. 6.1: SPL measured at 1 m in hover
arm_m: 0.1065                  # DJI specification: 213 mm diagonal wheelbase, halved
# Drag: lambda_h from DJI's 16 m/s top speed (S mode) at an estimated 30 deg maximum tilt:
# m g tan(30 deg) = lambda_h 16^2  ->  0.249 * 9.81 * 0.577 / 256 = 0.0055 N s^2/m^2.
drag_h_n_s2_m2: 0.0055
# lambda_v from DJI's 5 m/s maximum ascent at the estimated 2.0 thrust-to-weight:
# (2.0 - 1) m g = lambda_v 5^2 -> 0.098 N s^2/m^2 (an estimate: rotor inflow dominates).
drag_v_n_s2_m2: 0.098
# Estimate: four 14 g motor+prop masses at 0.1065 m plus a 190 g body of 8 cm radius of
# gyration: 4 * 0.014 * 0.1065^2 + 0.190 * 0.04^2 = 9.4e-4 kg m^2.
inertia_zz_kg_m2: 9.4e-4
# Estimate: the ratio of torque to thrust coefficients of small 2-blade props is about
# 0.01-0.02 m (prop diameter 120 mm; k_Q / k_T ~ 0.012 m).
torque_to_thrust_m: 0.012
max_thrust_to_weight: 2.0      # estimate for a 249 g class quadcopter
sound:
  # Estimate from published DJI Mini 2 spectra: the BPF dominates, harmonics fall ~3 dB each.
  harmonics_db: [0, -2, -5, -7, -9, -11, -13, -15, -17, -19]
  shaft_line_db: -14           # once-per-revolution line (prop imbalance), estimate
  broadband_db: -4             # broadband rotor noise vs total tonal power, estimate
  rpm_jitter: 0.003            # rms relative rpm wander (ESC control), estimate
