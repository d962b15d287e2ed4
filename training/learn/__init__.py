"""Learning (paper sections 3.3-3.5): the networks (``nets``), their training on a data set
(``train``, with the epoch loops in ``engine``), the ONNX export of a finished run as a bundle
(``export``), and the calibrations export fits on fresh synthetic samples through the exported
files (``calibration``: the softmax temperature; ``blend_gain``; ``node_gains``)."""
