# Paper Sec. 7.1, Fig. 21: the same flight with a fourth array at point X in region C.
base: warehouse_3arrays.yaml
name: warehouse_4arrays
site: warehouse_fig18_4arrays
