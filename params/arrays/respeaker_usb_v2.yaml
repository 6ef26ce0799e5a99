# Seeed ReSpeaker USB Mic Array v2.0 (XMOS XVF-3000) with the 6-channel 48 kHz firmware
# (6_channels_firmware.bin, AGC off): channel 0 is processed audio, channels 1-4 the raw
# microphones, channel 5 the playback reference. Mics on the axes at 32 mm.
name: respeaker_usb_v2
device_channels: 6
channels: [1, 2, 3, 4]
mics_m:
  - [-0.032,  0.0,   0.0]
  - [ 0.0,   -0.032, 0.0]
  - [ 0.032,  0.0,   0.0]
  - [ 0.0,    0.032, 0.0]
