# The warehouse of paper Sec. 7.1 / Fig. 18 with four arrays: warehouse_fig18_3arrays plus
# a fourth array at point X inside region C (x >= 21, behind the rack wall), which the
# paper adds to remove region C's dead zone. Layout reconstructed from the text; sizes are
# estimates (see warehouse_fig18_3arrays.yaml for the regions).
name: warehouse_fig18_4arrays
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [30.0, 20.0, 8.0]
  reflection: {walls: 0.7, floor: 0.8, ceiling: 0.5}   # metal cladding, concrete floor
temperature_c: 18.0
obstacles:
  - {name: rack_b1, min_m: [12.0, 3.0, 0.0], max_m: [13.0, 15.0, 4.0]}
  - {name: rack_b2, min_m: [16.0, 3.0, 0.0], max_m: [17.0, 15.0, 4.0]}
  - {name: rack_wall_c, min_m: [20.0, 0.0, 0.0], max_m: [21.0, 16.5, 6.0]}
arrays:
  - {id: mic1, geometry: respeaker_6mic, position_m: [1.0, 1.0, 0.05], yaw_deg: 0.0}
  - {id: mic2, geometry: respeaker_6mic, position_m: [1.0, 19.0, 0.05], yaw_deg: 0.0}
  - {id: mic3, geometry: respeaker_6mic, position_m: [10.0, 0.5, 0.05], yaw_deg: 0.0}
  - {id: mic4, geometry: respeaker_6mic, position_m: [29.0, 1.0, 0.05], yaw_deg: 0.0}   # point X
