# The paper's experiment hall (Sec. 6.1, Fig. 11b) in LoS: an 18 m x 18 m x 5 m hall, nothing
# in the middle. The squares of Sec. 6.2/6.3 are centred on (9, 9); the ReSpeaker 6-mic
# array lies on the floor (5 cm stand, facing up) at the middle of the south side. Dimensions and reflection
# coefficients (pressure: painted walls 0.5, concrete floor 0.6, ceiling 0.4) are
# estimates: the paper gives the trajectories, not the hall.
name: paper_lab_los
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [18.0, 18.0, 5.0]
  reflection: {walls: 0.5, floor: 0.6, ceiling: 0.4}
temperature_c: 20.0
arrays:
  - {id: a1, geometry: respeaker_6mic, position_m: [9.0, 0.8, 0.05], yaw_deg: 0.0}
