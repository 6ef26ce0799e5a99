# Paper Sec. 6.3, Fig. 15: accuracy against flight speed. Horizontal legs of 8 m along
# y = 9 at 0.5 ... 3.0 m/s (back and forth), then climbs and descents of 2 m at
# 0.25 ... 1.0 m/s, with 2 s hovers between; LoS hall, one 6-mic array. Bin errors by the
# speed in truth.csv (finite differences of the positions).
base: square_10m_los.yaml
name: velocity_sweep
start_m: [5.0, 9.0, 0.0]
route_from_plan: false
flight: {accel_m_s2: 1.5}
plan:
  - hover: {duration_s: 2.0}
  - vertical: {to_z_m: 1.5, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: 8.0, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: -8.0, speed_m_s: 1.0}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: 8.0, speed_m_s: 1.5}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: -8.0, speed_m_s: 2.0}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: 8.0, speed_m_s: 2.5}
  - hover: {duration_s: 2.0}
  - horizontal: {dx_m: -8.0, speed_m_s: 3.0}
  - hover: {duration_s: 2.0}
  - vertical: {dz_m: 2.0, speed_m_s: 0.25}
  - hover: {duration_s: 2.0}
  - vertical: {dz_m: -2.0, speed_m_s: 0.5}
  - hover: {duration_s: 2.0}
  - vertical: {dz_m: 2.0, speed_m_s: 0.75}
  - hover: {duration_s: 2.0}
  - vertical: {dz_m: -2.0, speed_m_s: 1.0}
  - hover: {duration_s: 2.0}
