# The paper's hall in NLoS (Sec. 6.1): a shelf in front of the array, 1.5 m from it,
# 7 m wide and 2.2 m high, so that no straight line from anywhere on the 10 m square
# (x, y in [4, 14], z = 1.5) to the array is free: only diffracted and reflected sound
# arrives (paper Fig. 10's dashed curves). At 1.5 m (not closer) the shelf's top edge is
# seen ~50 deg up from the floor-mounted array: hovering gives a biased but steady DoA,
# moving an erratic one, as Fig. 10(a)/(b) show; closer, the edge is nearly overhead.
name: paper_lab_nlos
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [18.0, 18.0, 5.0]
  reflection: {walls: 0.5, floor: 0.6, ceiling: 0.4}
temperature_c: 20.0
obstacles:
  - {name: shelf_front_a1, min_m: [5.5, 2.3, 0.0], max_m: [12.5, 2.7, 2.2]}
arrays:
  - {id: a1, geometry: respeaker_6mic, position_m: [9.0, 0.8, 0.05], yaw_deg: 0.0}
