# The demo: a DJI Mini 2 takes off in the small lab, hovers, climbs, flies, yaws, flies
# again and descends (a little of each basic motion, ~21 s), heard by one 6-mic array.
name: default
site: lab_small
drone: dji_mini2
sample_rate_hz: 48000
start_m: [4.0, 2.5, 0.0]
start_yaw_deg: 90.0
plan:
  - hover: {duration_s: 1.5}
  - vertical: {dz_m: 1.5, speed_m_s: 0.6}
  - hover: {duration_s: 1.5}
  - horizontal: {dx_m: 2.5, speed_m_s: 1.2}
  - hover: {duration_s: 1.0}
  - yaw: {angle_deg: 90, rate_deg_s: 60}
  - hover: {duration_s: 1.0}
  - horizontal: {dy_m: 2.0, speed_m_s: 1.0}
  - hover: {duration_s: 1.0}
  - vertical: {dz_m: -0.7, speed_m_s: 0.5}
  - hover: {duration_s: 1.5}
noise:
  ambient_db: 35.0
  mic_self_noise_db: 35.0
