"""Evaluation (paper section 4, Table 1): the metrics (``metrics``: accuracy, dist_3D, IoU), a
bundle evaluated through onnxruntime on a data set's test and evaluation splits, with its report
and figures (``evaluate``), and the summary table of several bundles (``summary``)."""
