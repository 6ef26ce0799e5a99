# Paper Fig. 14: the 15 m square in PLoS (shelves in the middle).
base: square_15m_los.yaml
name: square_15m_plos
site: paper_lab_plos
