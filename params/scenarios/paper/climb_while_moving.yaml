# Combined moves for the tracker (beyond the paper's four basic motions): climbing and
# descending while flying forward. truth.csv labels these legs 'horizontal' (the dominant
# signature: split BPF families and a moving DoA; see aim_mav.sim.flight.Segment).
name: climb_while_moving
site: paper_lab_los
drone: dji_mini2
sample_rate_hz: 48000
start_m: [5.0, 5.0, 0.0]
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 1.0, speed_m_s: 0.5}
  - hover: {duration_s: 1.5}
  - move: {by_m: [6.0, 0.0, 1.5], speed_m_s: 1.2}
  - hover: {duration_s: 1.5}
  - move: {by_m: [0.0, 6.0, -1.0], speed_m_s: 1.2}
  - hover: {duration_s: 1.5}
  - move: {to_m: [5.0, 5.0, 1.0], speed_m_s: 1.5}
  - hover: {duration_s: 1.5}
  - vertical: {to_z_m: 0.0, speed_m_s: 0.5}
  - hover: {duration_s: 1.0}
noise: {ambient_db: 35.0, mic_self_noise_db: 35.0}
