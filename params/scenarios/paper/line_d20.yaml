# Paper Sec. 7.2, Fig. 22: three arrays in a line, d = 20 m apart; the drone flies the
# length of the line (x = 2 -> 48) 3 m from it at 2 m height and 1.5 m/s, and back.
name: line_d20
site: line_d20
drone: dji_mini2
sample_rate_hz: 48000
start_m: [2.0, 4.0, 0.0]
route_from_plan: true
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 2.0, speed_m_s: 0.6}
  - hover: {duration_s: 1.0}
  - horizontal: {to_m: [48.0, 4.0], speed_m_s: 1.5}
  - hover: {duration_s: 2.0}
  - horizontal: {to_m: [2.0, 4.0], speed_m_s: 1.5}
  - hover: {duration_s: 1.0}
noise:
  ambient_db: 40.0
  mic_self_noise_db: 35.0
