"""Going past the study: actuator placement, parameter sweeps (local processes or Dask), and
what a modal reduction changes in each index.

Modules: :mod:`~flexdamp.explore.placement` (the search), :mod:`~flexdamp.explore.sweep`
(:func:`~flexdamp.explore.sweep.run_sweep`, over ``sweep_spec``, ``sweep_run`` and
``sweep_store``), :mod:`~flexdamp.explore.pool` (running many small jobs here, in local
processes or on Dask), :mod:`~flexdamp.explore.reduction`, :mod:`~flexdamp.explore.sampling` (the
indices of a sampled controller against its rate, the lowest safe rate).

Layer 9 of the pipeline. May import every layer below it, up to :mod:`flexdamp.study`.
Submodules are imported on demand (``from flexdamp.explore.sweep import run_sweep``).
"""
