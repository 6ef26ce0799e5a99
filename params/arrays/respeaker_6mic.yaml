# Seeed ReSpeaker 6-Mic Circular Array kit for Raspberry Pi.
# Radius 46.3 mm (diagonal pairs 92.6 mm, the paper's 9.26 cm). Mics in the order the
# card delivers them, at 120, 180, 240, 300, 0 and 60 degrees counter-clockwise from the
# array x-axis. The AC108 codec pair delivers 8 channels; microphones are channels 0-5
# (6 and 7 are the playback loop-back).
name: respeaker_6mic
device_channels: 8
channels: [0, 1, 2, 3, 4, 5]
mics_m:
  - [-0.02315,  0.040097, 0.0]   # 120 deg
  - [-0.04630,  0.00000000, 0.0]   # 180 deg
  - [-0.02315, -0.040097, 0.0]   # 240 deg
  - [ 0.02315, -0.040097, 0.0]   # 300 deg
  - [ 0.04630,  0.00000000, 0.0]   #   0 deg
  - [ 0.02315,  0.040097, 0.0]   #  60 deg
