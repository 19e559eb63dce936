"""Measuring the trade: the float64 reference renderer, the ray-cast ground truth, error metrics,
the catalogue of extreme cases, the ``mode = "auto"`` chooser and the machine description
every report carries. Nothing here is needed to render."""
