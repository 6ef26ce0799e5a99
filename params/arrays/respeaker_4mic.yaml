# Seeed ReSpeaker 4-Mic Array for Raspberry Pi (AC108, 4 channels).
# Mics on the axes at 40.5 mm from the centre (diagonal 81 mm; the paper quotes 9.19 cm
# between diagonal capsules measured edge to edge). Channel order as ODAS's configuration
# for this board lists them; check yours with a tap test (`aim-mav doa` on a clap).
name: respeaker_4mic
device_channels: 4
channels: [0, 1, 2, 3]
mics_m:
  - [-0.0405,  0.0,    0.0]
  - [ 0.0,    -0.0405, 0.0]
  - [ 0.0405,  0.0,    0.0]
  - [ 0.0,     0.0405, 0.0]
