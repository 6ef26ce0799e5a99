# The warehouse of paper Sec. 7.1 / Fig. 18 (layout reconstructed from the text; sizes are
# estimates): 30 m x 20 m x 8 m. Region A (x < 10) is open floor; region B (10 <= x < 20)
# holds two 4 m racks along y; region C (x >= 21) lies behind a 6 m high rack wall at
# x = 20..21 that runs from the south wall to y = 16.5, leaving a passage along the north
# wall. MIC 1-3 cover A and B; from all three, region C is behind the rack wall.
name: warehouse_fig18_3arrays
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
