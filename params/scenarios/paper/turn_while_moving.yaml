# Combined moves: yawing while flying (labelled 'horizontal' in truth.csv), and a route
# flown nose-first (a yaw toward each leg, then the leg).
name: turn_while_moving
site: paper_lab_los
drone: dji_mini2
sample_rate_hz: 48000
start_m: [5.0, 5.0, 1.5]
plan:
  - hover: {duration_s: 2.0}
  - move: {by_m: [6.0, 0.0, 0.0], speed_m_s: 1.0, yaw_deg: 90.0}
  - hover: {duration_s: 1.5}
  - move: {by_m: [0.0, 6.0, 0.0], speed_m_s: 1.0, yaw_deg: -180.0}
  - hover: {duration_s: 1.5}
  - waypoints: {points_m: [[5.0, 11.0, 1.5], [5.0, 5.0, 1.5], [11.0, 5.0, 1.5]], speed_m_s: 1.0, face_motion: true, yaw_rate_deg_s: 60.0, pause_s: 1.0}
  - hover: {duration_s: 1.0}
noise: {ambient_db: 35.0, mic_self_noise_db: 35.0}
