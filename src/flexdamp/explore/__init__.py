"""Going past the study: actuator placement, parameter sweeps (local processes or Dask), and
what a modal reduction changes in each index.

Layer 9 of the pipeline. May import every layer below it, up to :mod:`flexdamp.study`.
Submodules are imported on demand (``from flexdamp.explore.sweep import run_sweep``).
"""
