# paper_lab_plos (shelves in the middle) heard by the ReSpeaker 4-mic array instead of
# the 6-mic one (paper Fig. 16). Keep the two files identical apart from the array.
name: paper_lab_plos_4mic
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [18.0, 18.0, 5.0]
  reflection: {walls: 0.5, floor: 0.6, ceiling: 0.4}
temperature_c: 20.0
obstacles:
  - {name: shelf_ew, min_m: [7.5, 8.6, 0.0], max_m: [10.5, 9.1, 2.2]}
  - {name: shelf_ns, min_m: [8.75, 9.6, 0.0], max_m: [9.25, 10.6, 2.2]}
arrays:
  - {id: a1, geometry: respeaker_4mic, position_m: [9.0, 0.8, 0.05], yaw_deg: 0.0}
