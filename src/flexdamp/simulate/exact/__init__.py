"""The exact engine (private): piecewise matrix-exponential propagation of the saturated loop.

Within a saturation region the solution and every quadratic index are exact
matrix-exponential expressions (see :mod:`.regions`), so the stiff motor pole
costs nothing. The only approximation is *where* a motor enters or leaves
saturation: each step is checked at its end and along the cubic Hermite
interpolant of the commanded voltage; a failed step's interpolant says where the
switch is, the steps up to it are taken at once, and the last stretch (or the whole
failed step, where it is short enough) is one Taylor piece of the region's flow
(:mod:`.taylor`), whose command polynomial gives the first sub-step outside the
region on the finest time grid (``h 2^-levels``). The base step follows the
lightly damped modes that still move the commands (see :func:`.switch.content_step`),
coarsened as far as the content measured on exact samples after each switch allows
(:func:`.switch.measured_coarsening`: the modal bound overstates it where the
eigenbasis is ill-conditioned).
Time is kept as an integer count of the finest step (:mod:`.grid`); outputs fall on an exact
grid (a step across an output time is propagated exactly to it).

Once the state enters an ellipsoid ``x'Px <= c`` that lies inside the linear
region (``P`` a Lyapunov matrix of the unsaturated loop), no motor can saturate
again: the rest is linear and is stepped in vectorised blocks, or, when only the
indices are wanted, added exactly from Lyapunov equations.

Modules: :mod:`.solver` (:class:`ExactSolver`, :func:`run_exact`), its phases :mod:`.saturated`
and :mod:`.linear`, :mod:`.records` (what a step writes into the tally); :mod:`.regions`
(a region, the regions of a run), :mod:`.propagators`, :mod:`.integrals` and :mod:`.gram`
(a region's exact steps and integrals), :mod:`.store` (their memory), :mod:`.switch` (the
switch checks and the base step), :mod:`.taylor` (Taylor pieces), :mod:`.power_split`;
:mod:`.probe` (the probe's named blocks), :mod:`.grid` (the clock); :mod:`.kernels` (the
innermost routines, compiled by numba where it is installed, from :mod:`._loops`).

:func:`run_exact` is the entry point :func:`flexdamp.simulate.simulate` calls.
"""

from .solver import ExactSolver, run_exact

__all__ = ["ExactSolver", "run_exact"]
