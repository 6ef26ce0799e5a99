# Paper Sec. 7.2 / Fig. 22: a long, narrow warehouse with three equally spaced arrays in a
# line, d = 5 m apart (x = 5, 10, 15), along the south wall; the drone flies along
# the line 3 m from it. Hall 20 m x 8 m x 6 m (estimate).
name: line_d5
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [20.0, 8.0, 6.0]
  reflection: {walls: 0.6, floor: 0.7, ceiling: 0.5}
temperature_c: 20.0
arrays:
  - {id: a1, geometry: respeaker_6mic, position_m: [5.0, 1.0, 0.05]}
  - {id: a2, geometry: respeaker_6mic, position_m: [10.0, 1.0, 0.05]}
  - {id: a3, geometry: respeaker_6mic, position_m: [15.0, 1.0, 0.05]}
