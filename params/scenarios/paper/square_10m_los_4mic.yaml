# Paper Sec. 6.3, Fig. 16: the 10 m square in LoS heard by the ReSpeaker 4-mic array.
base: square_10m_los.yaml
name: square_10m_los_4mic
site: paper_lab_los_4mic
