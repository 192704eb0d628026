"""Hand a :class:`~formulations.model.LinearModel` to HiGHS, through cvxpy or highspy.

The default path is cvxpy (``solver="HIGHS"``): the sparse blocks go in as
``A @ x <= b`` with scipy matrices, which cvxpy canonicalises quickly.
HiGHS's information object comes back in ``problem.solver_stats.extra_stats``
(a ``highspy.HighsInfo`` in cvxpy >= 1.6), which carries ``mip_dual_bound``
and whether an incumbent exists.

cvxpy (1.9 here) does *not* pass ``Variable.value`` to HiGHS as a MIP start:
its HiGHS ``warm_start`` only reuses the solution of a previous solve of the
same problem object (cvxpy PR #2796; MIP starts from ``Variable.value`` are
the open PR #3490). A start from a plan therefore goes through highspy
directly (``Highs.setSolution``), on the very same matrices, and the same
status table (:mod:`formulations.status`) reads the outcome.

HiGHS prints a banner on stdout the first time a ``Highs`` object is made;
:func:`_quiet_banner` swallows it once so that ``--json`` output stays clean.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from dpcopt.deadline import Deadline
from formulations.model import LinearModel
from formulations.status import kind_of

__all__ = ["SolverRun", "run_highs", "INTERFACES"]

INTERFACES = ("cvxpy", "highspy")
_FEASIBLE = 2  # HiGHS kSolutionStatusFeasible
_BANNER_DONE = False
POLL = 0.1  # seconds between looks at the deadline while HiGHS runs in its thread
GRACE = 1.5  # seconds HiGHS gets to honour an interrupt before it is abandoned


@dataclass(frozen=True)
class SolverRun:
    """What came back from HiGHS, before the contract's reading of it.

    Attributes
    ----------
    interface : {"highspy", "cvxpy"}
        How HiGHS was called.
    raw_status : str
        HiGHS's model status name (highspy) or cvxpy's status string, mapped to a
        contract status through :func:`formulations.status.kind_of` (``kind``).
    x : ndarray or None
        The primal solution over the model's columns, when there is one.
    objective : float or None
        Its objective value.
    bound : float or None
        The proved dual bound (MIP) or the LP optimum.
    solve_time : float
        Seconds spent in HiGHS.
    nodes : int or None
        Branch-and-bound nodes (MIP only).

    Examples
    --------
    >>> run = SolverRun("highspy", "kOptimal", None, 3.0, 3.0, 0.01)
    >>> run.kind, run.bound
    ('optimal', 3.0)
    """

    interface: str
    raw_status: str
    x: np.ndarray | None
    objective: float | None
    bound: float | None
    solve_time: float
    nodes: int | None = None

    @property
    def kind(self) -> str:
        """The contract's reading of ``raw_status`` (:func:`formulations.status.kind_of`)."""
        return kind_of(self.raw_status)


def _quiet_banner() -> None:
    """Create the first ``Highs`` with stdout pointed at /dev/null (the banner is printed once)."""
    global _BANNER_DONE
    if _BANNER_DONE:
        return
    import highspy

    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (some embedded interpreters): nothing to protect
        highspy.Highs()
        _BANNER_DONE = True
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)
    _BANNER_DONE = True


def run_highs(
    model: LinearModel,
    *,
    integral: bool,
    deadline: Deadline | None = None,
    mip_gap: float | None = None,
    start: np.ndarray | None = None,
    interface: str = "highspy",
    progress: bool = False,
    verbose: bool = False,
    label: str = "milp",
) -> SolverRun:
    """Solve ``model`` (the MILP if ``integral``, else its LP relaxation) with HiGHS.

    Parameters
    ----------
    model : LinearModel
    integral : bool
    deadline : Deadline, optional
        HiGHS gets only the time that remains; through highspy a solve that
        overruns it (presolve included) is interrupted, and abandoned
        :data:`GRACE` seconds after that if HiGHS does not return.
    mip_gap : float, optional
    start : 0/1 array, optional
        A MIP start (requires ``interface="highspy"``).
    interface : {"highspy", "cvxpy"}
        cvxpy cannot be interrupted: only HiGHS's own ``time_limit`` holds it.
    progress : bool
        A one-line tqdm bar on stderr (bound, incumbent, gap, elapsed).
    verbose : bool
        HiGHS's raw log on stderr instead of the bar.
    label : str
        The bar's name.
    """
    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {INTERFACES}, got {interface!r}")
    if start is not None and interface != "highspy":
        raise ValueError("a MIP start needs interface='highspy' (cvxpy does not pass it to HiGHS)")
    _quiet_banner()
    options: dict[str, object] = {}
    left = None if deadline is None else deadline.remaining()
    if left is not None:
        options["time_limit"] = float(max(left, 1e-3))
    if integral and mip_gap is not None:
        options["mip_rel_gap"] = float(mip_gap)
    if not integral:
        # The relaxations are large and degenerate: the interior point method (with
        # crossover, so the solution is a vertex) beat dual simplex 5-10x on them.
        options["solver"] = "ipm"
    if interface == "cvxpy":
        return _run_cvxpy(model, integral, options)
    return _run_highspy(model, integral, options, start, deadline, progress, verbose, label)


def _run_cvxpy(model: LinearModel, integral: bool, options: dict) -> SolverRun:
    import cvxpy as cp

    nb, n = model.num_binary, model.num_variables
    arcs = cp.Variable(nb, boolean=True) if integral else cp.Variable(nb, bounds=[0, 1])
    occupancy = cp.Variable(n - nb, bounds=[0, 1])

    def times(a: sp.csr_matrix):
        a = a.tocsc()
        return a[:, :nb] @ arcs + a[:, nb:] @ occupancy

    constraints = [times(model.a_eq) == model.b_eq]
    if model.a_ub.shape[0]:
        constraints.append(times(model.a_ub) <= model.b_ub)
    objective = cp.Minimize(model.c[:nb] @ arcs + model.c[nb:] @ occupancy)
    problem = cp.Problem(objective, constraints)
    started = time.perf_counter()
    with warnings.catch_warnings():
        # At a limit cvxpy warns "may be inaccurate"; the status table reads the limit instead.
        warnings.simplefilter("ignore", UserWarning)
        # nested, because HiGHS' option "solver" clashes with cvxpy's keyword
        problem.solve(solver="HIGHS", verbose=False, highs_options=dict(options))
    elapsed = time.perf_counter() - started
    info = problem.solver_stats.extra_stats if problem.solver_stats is not None else None
    has_value = arcs.value is not None and occupancy.value is not None
    feasible = has_value and (
        getattr(info, "primal_solution_status", _FEASIBLE) == _FEASIBLE
        if info is not None
        else True
    )
    x = np.concatenate([arcs.value, occupancy.value]) if feasible else None
    obj = float(model.c @ x) if x is not None else None
    bound = _bound(info, integral, problem.status == "optimal", obj)
    nodes = int(getattr(info, "mip_node_count", -1)) if info is not None and integral else None
    return SolverRun("cvxpy", str(problem.status), x, obj, bound, elapsed, nodes)


def _bound(info, integral: bool, optimal: bool, objective: float | None) -> float | None:
    if integral:
        value = getattr(info, "mip_dual_bound", None) if info is not None else None
        if value is None and optimal:
            value = objective
        return None if value is None else float(value)
    return objective if optimal else None


def _run_highspy(
    model: LinearModel,
    integral: bool,
    options: dict,
    start: np.ndarray | None,
    deadline: Deadline | None,
    progress: bool,
    verbose: bool,
    label: str,
) -> SolverRun:
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", bool(verbose))
    if verbose:
        h.setOptionValue("log_to_console", False)
        h.cbLogging.subscribe(lambda e: sys.stderr.write(e.message))
    for key, value in options.items():
        h.setOptionValue(key, value)
    h.passModel(_highs_lp(model, integral, highspy))
    if start is not None:
        sol = highspy.HighsSolution()
        sol.col_value = np.asarray(start, dtype=float)
        sol.value_valid = True
        h.setSolution(sol)
    global _MIP_INTERRUPT
    if _MIP_INTERRUPT is None:
        _MIP_INTERRUPT = _mip_interrupt_type()
    watch = _Watch(deadline)
    for cb in (h.cbSimplexInterrupt, h.cbIpmInterrupt, h.cbMipInterrupt):
        cb.subscribe(watch.interrupt)
    if integral:
        h.cbMipLogging.subscribe(watch.record)
        h.cbMipImprovingSolution.subscribe(watch.record)
    started = time.perf_counter()
    finished = _wait(h, watch, deadline, progress and not verbose, label)
    elapsed = time.perf_counter() - started
    if not finished:  # HiGHS ignored the interrupt (e.g. deep in presolve): abandon it
        bound = watch.dual if integral and math.isfinite(watch.dual) else None
        return SolverRun("highspy", "kInterrupt", None, None, bound, elapsed, None)
    raw = h.getModelStatus().name
    info = h.getInfo()
    x = None
    if info.primal_solution_status == _FEASIBLE:
        x = np.asarray(h.getSolution().col_value, dtype=float)
    obj = float(model.c @ x) if x is not None else None
    bound = _bound(info, integral, raw == "kOptimal", obj)
    nodes = int(info.mip_node_count) if integral else None
    return SolverRun("highspy", raw, x, obj, bound, elapsed, nodes)


def _highs_lp(model: LinearModel, integral: bool, highspy):
    inf = highspy.kHighsInf
    a = sp.vstack([model.a_eq, model.a_ub], format="csc")
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = a.shape[1], a.shape[0]
    lp.col_cost_ = model.c
    lp.col_lower_ = np.zeros(a.shape[1])
    lp.col_upper_ = np.ones(a.shape[1])
    lp.row_lower_ = np.concatenate([model.b_eq, np.full(len(model.b_ub), -inf)])
    lp.row_upper_ = np.concatenate([model.b_eq, model.b_ub])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = a.indptr
    lp.a_matrix_.index_ = a.indices
    lp.a_matrix_.value_ = a.data
    if integral:
        kinds = [highspy.HighsVarType.kInteger] * model.num_binary
        kinds += [highspy.HighsVarType.kContinuous] * (a.shape[1] - model.num_binary)
        lp.integrality_ = kinds
    return lp


def _mip_interrupt_type():
    from highspy import cb

    return cb.HighsCallbackType.kCallbackMipInterrupt


_MIP_INTERRUPT = None  # set on first use (highspy is imported lazily)


class _Watch:
    """Read by HiGHS's callbacks (solver thread): stop at the deadline; last bound and incumbent."""

    def __init__(self, deadline: Deadline | None) -> None:
        self.deadline = deadline
        self.stop = False
        self.primal = math.inf
        self.dual = -math.inf

    def interrupt(self, event) -> None:
        if int(event.callback_type) == int(
            _MIP_INTERRUPT
        ):  # also fires without a log: read the bounds
            self.record(event)
        if self.stop or (self.deadline is not None and self.deadline.expired()):
            event.interrupt()

    def record(self, event) -> None:
        out = event.data_out
        primal, dual = float(out.mip_primal_bound), float(out.mip_dual_bound)
        if math.isfinite(primal) and abs(primal) < 1e30:
            self.primal = min(self.primal, primal)
        if math.isfinite(dual) and abs(dual) < 1e30:
            self.dual = max(self.dual, dual)


def _wait(h, watch: _Watch, deadline: Deadline | None, bar_on: bool, label: str) -> bool:
    """Run HiGHS in its thread, polling the deadline; False if it had to be abandoned."""
    from tqdm import tqdm

    bar = tqdm(
        desc=label, file=sys.stderr, disable=not bar_on, leave=False,
        bar_format="{desc}: {elapsed}{postfix}",
    )  # fmt: skip
    thread = h.startSolve()
    try:
        abandon_at = math.inf
        while True:
            done, _ = h.wait(POLL)
            if done:
                return True
            if bar_on:
                bar.set_postfix_str(_progress_line(watch), refresh=False)
                bar.update(0)
            if deadline is not None and deadline.expired():
                if not watch.stop:
                    watch.stop = True
                    abandon_at = time.perf_counter() + GRACE
                elif time.perf_counter() > abandon_at:
                    return not thread.is_alive()
    finally:
        bar.close()


def _progress_line(watch: _Watch) -> str:
    lower = f"{watch.dual:.6g}" if math.isfinite(watch.dual) else "-"
    upper = f"{watch.primal:.6g}" if math.isfinite(watch.primal) else "-"
    gap = "-"
    if math.isfinite(watch.dual) and math.isfinite(watch.primal):
        gap = f"{100 * (watch.primal - watch.dual) / max(abs(watch.primal), 1e-12):.2f}%"
    return f"bound {lower}  incumbent {upper}  gap {gap}"
