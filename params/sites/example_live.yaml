# Example site for live capture (`aim-mav run --site example_live --mavlink ...`):
# a 12 m x 10 m lab with two arrays on a Raspberry Pi / laptop. Replace the device names
# with what `aim-mav devices` prints for your host (it prints this `arrays:` block for the
# arrays it recognises), and measure each array's centre and yaw in the site frame
# (ENU metres about the site origin; yaw: array x-axis from site east, counter-clockwise).
#
#   device:   a fragment of the PortAudio/ALSA device name (the card name survives
#             re-plugging; avoid the "(hw:N,M)" index, which may change), or an index.
#             Omit it to take the one connected device recognised as the geometry.
#   channels: the device channel of each geometry microphone, in geometry order.
#             ReSpeaker 6-mic HAT: the card delivers 8 channels, mics are 0-5.
#             ReSpeaker USB v2.0 (6-channel firmware): mics are channels 1-4.
name: example_live
temperature_c: 21.0
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
room:
  min_m: [0.0, 0.0, 0.0]
  max_m: [12.0, 10.0, 4.0]
arrays:
  - id: a1
    geometry: respeaker_6mic
    device: "seeed-8mic-voicecard"
    channels: [0, 1, 2, 3, 4, 5]
    position_m: [6.0, 0.5, 1.0]
    yaw_deg: 90.0
  - id: a2
    geometry: respeaker_usb_v2
    device: "ReSpeaker 4 Mic Array"
    channels: [1, 2, 3, 4]
    position_m: [11.5, 5.0, 1.0]
    yaw_deg: 180.0
