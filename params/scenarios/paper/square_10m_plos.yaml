# Paper Fig. 12(b) / Fig. 14 (10 m, PLoS): the 10 m square with shelves in the middle.
base: square_10m_los.yaml
name: square_10m_plos
site: paper_lab_plos
