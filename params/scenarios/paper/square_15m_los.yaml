# Paper Sec. 6.3, Fig. 14: the 15 m x 15 m square (centred like the 10 m one), LoS.
base: square_10m_los.yaml
name: square_15m_los
start_m: [1.5, 1.5, 0.0]
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 1.5, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - waypoints:
      points_m: [[16.5, 1.5, 1.5], [16.5, 16.5, 1.5], [1.5, 16.5, 1.5], [1.5, 1.5, 1.5]]
      speed_m_s: 1.0
      pause_s: 1.5
  - vertical: {to_z_m: 0.0, speed_m_s: 0.5}
  - hover: {duration_s: 1.0}
