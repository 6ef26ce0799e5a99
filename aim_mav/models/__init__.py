"""Shipped model files (package data, no code).

``identifier.onnx`` + ``identifier.json``: the drone identifier (aim_mav.identify), an
LSTM over MFCC windows trained on simulator renders of every profile in params/drones
plus "no drone" and made-up-drone sound (the ``_background`` class, answered "unknown").
The JSON holds the class names, feature parameters, calibration (softmax temperature,
class means, shared precision, distance threshold), the training figures and the
sha256 of the ONNX file. Rebuild it, bit for bit, with::

    python tools/train_identifier.py --sim --seed 1 --out aim_mav/models/identifier.onnx
"""
