# Paper Sec. 6.3, Fig. 14: the 5 m x 5 m square (centred like the 10 m one), LoS.
base: square_10m_los.yaml
name: square_05m_los
start_m: [6.5, 6.5, 0.0]
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 1.5, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - waypoints:
      points_m: [[11.5, 6.5, 1.5], [11.5, 11.5, 1.5], [6.5, 11.5, 1.5], [6.5, 6.5, 1.5]]
      speed_m_s: 1.0
      pause_s: 1.5
  - vertical: {to_z_m: 0.0, speed_m_s: 0.5}
  - hover: {duration_s: 1.0}
