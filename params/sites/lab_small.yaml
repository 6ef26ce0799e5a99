# A small lab (8 m x 6 m x 3 m) with one ReSpeaker 6-mic array on the floor (a 5 cm stand, facing up) near a
# corner: the demo's site. Reflection coefficients (pressure) are estimates for painted
# concrete walls (0.6), a hard floor (0.7) and an acoustic-tile ceiling (0.4).
name: lab_small
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [8.0, 6.0, 3.0]
  reflection: {walls: 0.6, floor: 0.7, ceiling: 0.4}
temperature_c: 20.0
# Geodetic origin of the site frame (the PX4/ArduPilot SITL default location), so the
# demo's autopilot gets an EKF origin and QGroundControl can place the drone on a map.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
arrays:
  - id: a1
    geometry: respeaker_6mic
    position_m: [1.0, 1.0, 0.05]
    yaw_deg: 0.0
