# Paper Fig. 14: the 5 m square in PLoS (shelves in the middle).
base: square_05m_los.yaml
name: square_05m_plos
site: paper_lab_plos
