# Paper Sec. 6.3 (remark after Fig. 13): someone talking near the array. The 10 m LoS
# square with a speech-like source 2 m from the array at 60 dB SPL at 1 m.
base: square_10m_los.yaml
name: speech_interferer
noise:
  interferers:
    - {kind: speech, spl_1m_db: 60.0, position_m: [7.0, 0.8, 1.6]}
