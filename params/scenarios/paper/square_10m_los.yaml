# Paper Sec. 6.2, Fig. 12(a) (and the 10 m case of Fig. 14, the 6-mic case of Fig. 16):
# a DJI Mini 2 takes off at the square's south-west corner, flies the 10 m x 10 m square at
# 1.5 m and 1 m/s with short hovers at the corners, and lands; one 6-mic array, LoS.
name: square_10m_los
site: paper_lab_los
drone: dji_mini2
sample_rate_hz: 48000
start_m: [4.0, 4.0, 0.0]
route_from_plan: true
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 1.5, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - waypoints:
      points_m: [[14.0, 4.0, 1.5], [14.0, 14.0, 1.5], [4.0, 14.0, 1.5], [4.0, 4.0, 1.5]]
      speed_m_s: 1.0
      pause_s: 1.5
  - vertical: {to_z_m: 0.0, speed_m_s: 0.5}
  - hover: {duration_s: 1.0}
noise:
  ambient_db: 35.0          # a quiet hall
  mic_self_noise_db: 35.0   # ReSpeaker MEMS mics: 59 dB SNR re 94 dB SPL
