"""The exact engine as a solver object: :class:`ExactSolver` holds a run's state and advances it by
:meth:`~ExactSolver.step`, in the manner of SciPy's ``OdeSolver``; :func:`run_exact` runs one to
its end. The phases are its methods: the saturated phase and the approach to each switch
(:mod:`.saturated`), the linear phase once no motor can saturate again (:mod:`.linear`); what a
step adds to the tally and the samples go through :class:`.records.Records`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ...metrics import output_forms
from ..loop import ClosedLoop
from ..result import SimulationResult
from ..tally import Tally
from .grid import TimeGrid
from .linear import LinearPhase
from .probe import probe_layout
from .records import Records
from .regions import RegionCache
from .saturated import SaturatedPhase
from .switch import content_step

__all__ = ["ExactSolver", "run_exact"]


class ExactSolver(SaturatedPhase, LinearPhase):
    """One run of the exact engine from ``x0``, advanced by :meth:`step` (or to its end by :meth:`run`).

    It stops when the energy falls below ``energy_tol * E0`` (after ``t_record``), when the loop
    provably stops saturating (indices-only runs: the rest is added exactly), or at ``t_max``.
    ``h`` fixes the base (switch-detection) step; by default it starts from the modes that move
    the commands from ``x0`` (:func:`.switch.content_step`) and coarsens as they decay, never past
    ``out_dt``. The arguments are :func:`run_exact`'s.

    Attributes
    ----------
    t, t_units : float, int
        Time (s), and the same in units of the finest step (:class:`.grid.TimeGrid`, ``grid``).
    z, x, pr : ndarray
        The augmented state ``[x; 1]``, the state ``x``, and the probe at ``z``
        (:class:`.probe.ProbeLayout`, ``layout``).
    region, bounds : Region, (ndarray, ndarray)
        The saturation region of ``z`` and the range its commands must stay in (V).
    level, base, target : int
        The level of the next step (``None``: a Taylor piece of ``_taylor_units``), the base level
        (blocks of steps), and the coarsest base the modal bound allows now.
    tally : Tally
        The indices, saturation times, peaks and records so far.
    phase, status, ended_by : str
        ``"saturated"`` or ``"linear"`` (no motor can saturate again); ``"running"`` or
        ``"finished"``; why it finished (``energy_tolerance``, ``invariant_set`` or ``time_limit``).
    """

    def __init__(self, loop: ClosedLoop, x0: NDArray[np.float64], *, t_max: float, energy_tol: float,
                 t_record: float, out_dt: float, h: float | None, levels: int, power_split: bool,
                 store_bytes: float = 2**27):
        plant = loop.plant
        self.loop, self.n, m = loop, plant.n_states, plant.n_motors
        self.layout = probe_layout(m)
        self.adaptive, self.out_dt = h is None, out_dt
        self.energy_tol, self.power_split = energy_tol, power_split
        self.grid = g = TimeGrid.build(h or content_step(loop, x0, out_dt), out_dt, levels, t_max, t_record)
        # only the forms this run reports: with the power split, J_P is the sum of the motors' P_k
        keep = ["J", "J_D", "J_R"] + ([f"P{k}" for k in range(m)] if power_split else ["J_P"])
        keep += [k for k in ("J_S",) if k in loop.forms]  # structural dissipation, on a damped plant only
        forms = {k: loop.forms[k] for k in keep}
        outputs = {k: S for k, S in output_forms(plant).items() if k in forms}
        self.cache = RegionCache(plant.A, plant.B, loop.K, loop.V_max, forms, loop.current_matrix, g.h, levels,
                                 store_bytes, outputs)
        self._vmax = np.asarray(loop.V_max, dtype=float)
        self._finite = np.isfinite(self._vmax)
        self.WE = plant.energy_matrix
        self.WEb = _energy_matrix(self.WE)  # for blocks of states
        self.z = np.append(np.asarray(x0, dtype=float), 1.0)
        self.tally = Tally(loop, x0, self.cache.names, power_split=power_split)
        self.region = self.cache[self.cache.classify(loop.command(self.x))]
        self.pr = self.region.probe @ self.z
        # the motor powers P0..P{m-1} are consecutive forms: their integral matrices are a view
        names = self.cache.names
        self.per_step = slice(names.index("P0"), names.index("P0") + m) if power_split and m else None
        self.records = Records(self.tally, g, self.layout, self.n, self.per_step)
        self.records.sample(0.0, self.z, self.pr)
        self.t_units = 0
        self._start_saturated(levels)
        self.phase, self.status, self.ended_by = "saturated", "running", None
        self._result: SimulationResult | None = None

    @property
    def t(self) -> float:
        return self.grid.seconds(self.t_units)

    @property
    def x(self) -> NDArray[np.float64]:
        return self.z[: self.n]

    def step(self) -> str | None:
        """Advance by one accepted block of steps, single step or Taylor piece (the failed checks
        on the way are redone finer within the call), or, in the linear phase, one block.

        Returns ``None`` while the run goes on, else why it ended (``status`` is then
        ``"finished"`` and :meth:`finish` gives the result). Time never decreases.
        """
        if self.status != "running":
            raise RuntimeError("step: the run has finished")
        if self.phase == "linear":
            self._linear_step()
        else:
            start, why = self.t_units, None
            while why is None and self.t_units == start and self.t_units < self.grid.max_units:
                why = self._saturated_pass()
            if why is None and self.t_units >= self.grid.max_units:
                why = "time_limit"
            if why == "invariant_set" and (self.power_split or self.t_units < self.grid.rec_units):
                self._enter_linear_phase()  # the time series goes on (or t_record is still ahead)
            elif why is not None:
                self._end(why)
        return self.ended_by

    def run(self, progress: Callable[[float, float], None] | None = None) -> SimulationResult:
        """Step to the end and :meth:`finish`; ``progress(t, t_max)`` (s) after each step if given."""
        while self.status == "running":
            self.step()
            if progress is not None:
                progress(self.t, self.grid.seconds(self.grid.max_units))
        return self.finish()

    def finish(self) -> SimulationResult:
        """The result of the finished run: the last record, the deferred state forms, the tail."""
        if self.status != "finished":
            raise RuntimeError("finish: the run has not finished (step until status is 'finished')")
        if self._result is None:
            t = self.t
            if self.tally.last_time != t:
                self.records.sample(t, self.z, self.region.probe @ self.z)
            self.records.finish()  # the power split of the steps it kept
            self.tally.add_sums(self.cache.deferred_totals())  # the state forms of every exact step
            store, h = self.cache.store, self.grid.h
            stats = dict(regions=len(self.cache.visited), step=h, longest_step=h * 2.0**-self._longest,
                         store_MB=round(store.peak / 2**20, 1), rebuilt=store.rebuilt)
            store.clear()  # before the series are assembled
            self._result = self.tally.finish(t, self.x, self.ended_by, integrator="exact", **stats)
        return self._result

    def _end(self, why: str) -> None:
        self.status, self.ended_by = "finished", why


def _energy_matrix(WE: NDArray):
    """``W_E`` as a sparse matrix where it is (a finite element model's mass and stiffness are
    banded: 2 % of a 206-state model's entries), else as it is."""
    from scipy import sparse  # here: importing it costs 0.2 s at every CLI start-up

    return sparse.csr_array(WE) if np.count_nonzero(WE) <= 0.1 * WE.size else WE


def run_exact(
    loop: ClosedLoop,
    x0: NDArray[np.float64],
    *,
    t_max: float,
    energy_tol: float,
    t_record: float,
    out_dt: float,
    h: float | None,
    levels: int,
    power_split: bool,
    store_bytes: float = 2**27,
    progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Integrate from ``x0`` until the energy falls below ``energy_tol * E0`` (after ``t_record``,
    s), the loop provably stops saturating (indices-only runs), or ``t_max`` (s): an
    :class:`ExactSolver` run to its end.

    ``out_dt`` is the output interval (s); ``h`` fixes the base (switch-detection) step (s; by
    default adaptive); ``levels`` dyadic refinements of it locate the switches; ``power_split``
    also splits each motor's electrical energy into drawn and returned; ``store_bytes`` bounds
    the propagators and integral matrices kept; ``progress(t, t_max)`` is called after each step.
    """
    return ExactSolver(loop, x0, t_max=t_max, energy_tol=energy_tol, t_record=t_record, out_dt=out_dt, h=h,
                       levels=levels, power_split=power_split, store_bytes=store_bytes).run(progress)
