# Paper Fig. 16: the 10 m square in PLoS heard by the ReSpeaker 4-mic array.
base: square_10m_los.yaml
name: square_10m_plos_4mic
site: paper_lab_plos_4mic
