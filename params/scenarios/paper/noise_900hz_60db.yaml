# Paper Sec. 6.3, Fig. 13: the 10 m LoS square with a loudspeaker 2 m from the array
# playing noise centred on 900 Hz (100 Hz wide) at 60 dB SPL (at 1 m from the speaker).
base: square_10m_los.yaml
name: noise_900hz_60db
noise:
  interferers:
    - {kind: band, frequency_hz: 900.0, bandwidth_hz: 100.0, spl_1m_db: 60.0, position_m: [11.0, 0.8, 1.0]}
