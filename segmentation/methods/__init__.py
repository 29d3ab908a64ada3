"""The segmentation methods, one module each; :mod:`segmentation.registry` lists them by name."""
