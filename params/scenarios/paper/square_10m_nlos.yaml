# Paper Fig. 12(c)/(d): the 10 m square with a shelf in front of the array: every direct
# path is blocked (diffracted and reflected sound only).
base: square_10m_los.yaml
name: square_10m_nlos
site: paper_lab_nlos
