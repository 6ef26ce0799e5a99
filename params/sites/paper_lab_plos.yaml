# The paper's hall in PLoS (Sec. 6.1): steel shelves stacked with books and bricks in the
# middle of the area, so the drone is hidden from the array on part of each square (the
# far side). Two 2.2 m high shelves forming a T about the centre (9, 9), at least 0.9 m
# inside the 5 m square so that every square (also shifted by ~0.6 m) stays clear of them;
# sizes estimated.
name: paper_lab_plos
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [18.0, 18.0, 5.0]
  reflection: {walls: 0.5, floor: 0.6, ceiling: 0.4}
temperature_c: 20.0
obstacles:
  - {name: shelf_ew, min_m: [7.5, 8.6, 0.0], max_m: [10.5, 9.1, 2.2]}
  - {name: shelf_ns, min_m: [8.75, 9.6, 0.0], max_m: [9.25, 10.6, 2.2]}
arrays:
  - {id: a1, geometry: respeaker_6mic, position_m: [9.0, 0.8, 0.05], yaw_deg: 0.0}
