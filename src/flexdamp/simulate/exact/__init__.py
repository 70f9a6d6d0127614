"""The exact engine: piecewise matrix-exponential propagation of the saturated loop (private).

:func:`run_exact` is the entry point :func:`flexdamp.simulate.simulate` calls.
"""

from .solver import run_exact

__all__ = ["run_exact"]
