# paper_lab_los heard by the ReSpeaker 4-mic array instead of the 6-mic one (paper
# Fig. 16). Keep the two files identical apart from the array.
name: paper_lab_los_4mic
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [18.0, 18.0, 5.0]
  reflection: {walls: 0.5, floor: 0.6, ceiling: 0.4}
temperature_c: 20.0
arrays:
  - {id: a1, geometry: respeaker_4mic, position_m: [9.0, 0.8, 0.05], yaw_deg: 0.0}
