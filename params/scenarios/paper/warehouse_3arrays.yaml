# Paper Sec. 7.1, Fig. 18-20: the warehouse with MIC 1-3. The drone takes off in region A,
# flies north of the racks into region C (behind the rack wall, NLoS to all three
# arrays), hovers, yaws 180 deg, comes back through the aisle of region B and lands.
# ~70 s at 2 m/s (the paper's cycle is 30 s; our reconstructed layout is larger).
name: warehouse_3arrays
site: warehouse_fig18_3arrays
drone: dji_mini2
sample_rate_hz: 48000
start_m: [5.0, 10.0, 0.0]
route_from_plan: true
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 2.0, speed_m_s: 0.6}
  - waypoints: {points_m: [[8.0, 17.5, 2.0], [24.0, 17.5, 2.0], [25.0, 6.0, 2.0]], speed_m_s: 2.0, pause_s: 0.5}
  - hover: {duration_s: 3.0}
  - yaw: {angle_deg: 180.0, rate_deg_s: 60.0}
  - hover: {duration_s: 2.0}
  - waypoints:
      points_m: [[24.0, 17.5, 2.0], [14.5, 17.5, 2.0], [14.5, 5.0, 2.0], [14.5, 17.5, 2.0], [8.0, 17.5, 2.0], [5.0, 10.0, 2.0]]
      speed_m_s: 2.0
      pause_s: 0.5
  - vertical: {to_z_m: 0.0, speed_m_s: 0.6}
  - hover: {duration_s: 1.0}
noise:
  ambient_db: 45.0          # a working warehouse: ventilation, distant forklifts
  mic_self_noise_db: 35.0
