"""Solver routes on one NLP: IPOPT through cyipopt (exact derivatives) and scipy SLSQP (finite differences).

    min f(x)  s.t.  x_L <= x <= x_U,  g_L <= g(x) <= g_U

Both take an ``Oracle`` (``objective``, ``constraints`` and, for IPOPT,
``gradient``, ``jacobian``, ``hessian``) and report a ``SolverResult``.
SIGINT/SIGTERM during a solve stop it at the next iteration; the route then
raises ``Interrupted`` carrying the result at that iterate (status
``interrupted``; see ``motionspec.nlp.interrupts`` for why not by raising in a callback).
They are registered solver plugins (entry-point group ``motionspec.solvers``,
``Ipopt`` and ``ScipySlsqp`` below) declaring their ``capabilities``; the
pipeline looks a spec's ``solver.name`` up with ``SOLVERS[name]`` and asks
``solver_capabilities(name)`` what the oracle must provide.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from motionspec.errors import MotionspecError
from motionspec.nlp.interrupts import StopRequest, stop_on_signal
from motionspec.nlp.status import Status, from_ipopt
from motionspec.registry.plugin import PluginParams
from motionspec.registry.routes import SolverCapabilities, SolverPlugin

# Defaults chosen for these problems; every IPOPT option can be overridden from the spec.
IPOPT_DEFAULTS: dict[str, Any] = {
    "tol": 1e-6,
    "max_iter": 1000,
    # Monotone barrier from a small mu: the adaptive strategy drove mu to 1e-8 within ~20 iterations on
    # the lift and then crawled with tiny steps (80 iterations vs 28-57 measured over 20-80 nodes, same optimum).
    "mu_strategy": "monotone",
    "mu_init": 1e-3,
    "print_level": 0,
    "sb": "yes",  # no banner
    "linear_solver": "mumps",
    "hessian_approximation": "exact",
    "nlp_scaling_method": "gradient-based",
    # MUMPS' own row/column scaling costs more than it helps on these KKT systems (measured: half the
    # linear-algebra time of the lift, same iterations); IPOPT's gradient-based NLP scaling stays on.
    "mumps_permuting_scaling": 0,
    "mumps_scaling": 0,
    # AMD ordering: on the delivery's one NLP (13 921 x 13 921 KKT system) 28 % less factorization time per
    # iteration than MUMPS' automatic choice (METIS/PORD measured slower too); the lift is unchanged.
    "mumps_pivot_order": 0,
}

Progress = Callable[[int, float, float], None]  # (iteration, objective, primal infeasibility)


@dataclass
class SolverResult:
    x: np.ndarray
    status: Status
    message: str
    iterations: int
    objective: float
    solve_time_s: float
    solver: str
    history: list[tuple[int, float, float]] = field(default_factory=list)


@dataclass
class NLP:
    """The problem data both routes need."""

    oracle: Any
    x0: np.ndarray
    x_lower: np.ndarray
    x_upper: np.ndarray
    g_lower: np.ndarray
    g_upper: np.ndarray


class _IpoptAdapter:
    """The oracle as cyipopt's problem object; it keeps any exception of a callback itself.

    cyipopt loses exceptions raised in its Hessian callback (and then uses unfilled values; see
    ``motionspec.nlp.interrupts``), so no exception is left to cyipopt: the first one is stored in
    ``error``, IPOPT is told the evaluation failed (``CyIpoptEvaluationError``), ``intermediate``
    returns False (IPOPT stops) and ``solve_ipopt`` re-raises it after the solve.  ``intermediate``
    also returns False once ``stop`` is requested by SIGINT/SIGTERM.
    """

    def __init__(self, nlp: NLP, progress: Progress | None, stop: StopRequest | None = None):
        self.o = nlp.oracle
        self.progress = progress
        self.stop = stop or StopRequest()
        self.error: BaseException | None = None
        self.history: list[tuple[int, float, float]] = []

    def _call(self, fn, *args):
        from cyipopt import CyIpoptEvaluationError

        if self.error is not None:
            raise CyIpoptEvaluationError("an earlier callback failed")
        try:
            return fn(*args)
        except CyIpoptEvaluationError:
            raise
        except BaseException as exc:  # noqa: BLE001 - kept and re-raised after the solve, never left to cyipopt
            self.error = exc
            raise CyIpoptEvaluationError(f"{type(exc).__name__} in a callback") from None

    def objective(self, x):
        return self._call(self.o.objective, x)

    def gradient(self, x):
        return self._call(self.o.gradient, x)

    def constraints(self, x):
        return self._call(self.o.constraints, x)

    def jacobian(self, x):
        return self._call(self.o.jacobian, x)

    def jacobianstructure(self):
        return self.o.jacobian_structure()

    def hessian(self, x, lagrange, obj_factor):
        return self._call(self.o.hessian, x, np.asarray(lagrange), float(obj_factor))

    def hessianstructure(self):
        return self.o.hessian_structure()

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm, regularization_size,
                     alpha_du, alpha_pr, ls_trials):
        if self.error is not None or self.stop.requested:
            return False  # IPOPT stops: User_Requested_Stop, with the current iterate
        self.history.append((int(iter_count), float(obj_value), float(inf_pr)))
        if self.progress is not None:
            try:
                self.progress(int(iter_count), float(obj_value), float(inf_pr))
            except BaseException as exc:  # noqa: BLE001 - re-raised after the solve (cyipopt would replace it)
                self.error = exc
                return False
        return not self.stop.requested


def solve_ipopt(nlp: NLP, options: dict[str, Any] | None = None, progress: Progress | None = None) -> SolverResult:
    """IPOPT from ``nlp.x0``; ``Interrupted`` (with the result at the last iterate) on SIGINT/SIGTERM."""
    import cyipopt

    with stop_on_signal() as stop:
        return _solve_ipopt(cyipopt, nlp, options, progress, stop)


def _solve_ipopt(cyipopt, nlp: NLP, options, progress, stop: StopRequest) -> SolverResult:
    adapter = _IpoptAdapter(nlp, progress, stop)
    infinite = 1e20  # IPOPT's nlp_upper_bound_inf
    problem = cyipopt.Problem(
        n=len(nlp.x0), m=len(nlp.g_lower), problem_obj=adapter,
        lb=np.where(np.isfinite(nlp.x_lower), nlp.x_lower, -infinite),
        ub=np.where(np.isfinite(nlp.x_upper), nlp.x_upper, infinite),
        cl=np.where(np.isfinite(nlp.g_lower), nlp.g_lower, -infinite),
        cu=np.where(np.isfinite(nlp.g_upper), nlp.g_upper, infinite),
    )
    for key, value in {**IPOPT_DEFAULTS, **(options or {})}.items():
        _set_option(problem, key, value)
    start = time.perf_counter()
    x, info = problem.solve(np.asarray(nlp.x0, dtype=float))
    elapsed = time.perf_counter() - start
    if adapter.error is not None and not isinstance(adapter.error, KeyboardInterrupt):
        raise adapter.error
    message = info["status_msg"].decode() if isinstance(info["status_msg"], bytes) else str(info["status_msg"])
    iterations = adapter.history[-1][0] if adapter.history else 0
    status = from_ipopt(info["status"])
    if stop.requested or isinstance(adapter.error, KeyboardInterrupt):
        status, message = Status.INTERRUPTED, f"interrupted by {_signal_name(stop)} after {iterations} iterations"
    result = SolverResult(np.asarray(x), status, message, iterations, float(info["obj_val"]), elapsed, "ipopt",
                          adapter.history)
    if status is Status.INTERRUPTED:
        raise _interrupted(stop, result)
    return result


def _signal_name(stop: StopRequest) -> str:
    import signal

    return signal.Signals(stop.signum).name if stop.requested else "SIGINT"


def _interrupted(stop: StopRequest, result: SolverResult):
    """The ``Interrupted`` a route raises (a KeyboardInterrupt from a callback counts as SIGINT)."""
    import signal

    from motionspec.errors import Interrupted

    return Interrupted(stop.signum if stop.requested else signal.SIGINT, result)


class SolverOptionError(MotionspecError, ValueError):
    """A solver option from the spec is unknown or has the wrong type."""


def _set_option(problem, key: str, value) -> None:
    """IPOPT distinguishes integer and real options; YAML's 100 may be meant as 100.0.

    IPOPT prints a complaint to the process's standard output when an option has the other type
    ("Tried to set Option: ... of type Number, not of type Integer"), also when the retry as a real
    number then succeeds; its words are kept out of the console and go into the error when neither
    type is accepted.  What an accepted attempt's block captured is not IPOPT's complaint (that comes with a
    rejection), so it is written back to the console: whatever another thread printed meanwhile.
    """
    attempts = [value, float(value)] if isinstance(value, int) and not isinstance(value, bool) else [value]
    said = ""
    for attempt in attempts:
        with _ipopt_output() as output:
            try:
                problem.add_option(key, attempt)
                accepted = True
            except TypeError:
                accepted = False
        if accepted:
            _write_back(output.text)
            return
        said = said or output.text
    detail = f" (IPOPT: {' '.join(said.split())[:300]})" if said.strip() else ""
    raise SolverOptionError(
        f"IPOPT rejected option solver.options.{key} = {value!r}: unknown name or wrong type{detail}; "
        "see https://coin-or.github.io/Ipopt/OPTIONS.html for the names and types"
    )


class _Captured:
    text = ""


@contextmanager
def _ipopt_output():
    """What IPOPT writes to file descriptor 1 inside the block (its journalist writes there, not through
    Python's ``sys.stdout``), captured instead of printed.

    The descriptor belongs to the process: what another thread prints meanwhile (the block lasts one
    ``add_option``) lands in the capture too; ``_set_option`` writes an accepted option's capture back,
    a rejected one's goes into its error.
    """
    import os
    import sys
    import tempfile

    captured = _Captured()
    if sys.stdout is not None:
        sys.stdout.flush()
    with tempfile.TemporaryFile() as sink:
        try:
            saved = os.dup(1)
        except OSError:  # no descriptor 1 (a detached process): nothing to keep clean
            yield captured
            return
        _flush_c_stdout()
        os.dup2(sink.fileno(), 1)
        try:
            yield captured
        finally:
            _flush_c_stdout()
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace")


def _write_back(text: str) -> None:
    """``text`` to file descriptor 1, where it was going before ``_ipopt_output`` took it."""
    import os

    if text:
        try:
            os.write(1, text.encode("utf-8"))
        except OSError:  # descriptor 1 closed since: nowhere to write it
            pass


def _flush_c_stdout() -> None:
    """C's buffered stdout written out (an IPOPT build that prints through it keeps its text on its side of
    the redirect)."""
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask (not a POSIX process)
        pass


def solve_slsqp(nlp: NLP, options: dict[str, Any] | None = None, progress: Progress | None = None) -> SolverResult:
    """scipy SLSQP with 2-point finite-difference gradients and Jacobians (the baseline route).

    Variables with equal bounds (fixed Hermite end values, for example) are taken out of the
    decision vector, and rows that structurally depend on none of the remaining variables are
    left out: SLSQP's least-squares subproblem turns singular ("Singular matrix C in LSQ
    subproblem") on such constant rows. They are still evaluated and reported with the result.

    SIGINT/SIGTERM: every function evaluation and the per-iteration callback check the stop flag (one
    finite-difference gradient costs many evaluations); the route raises ``Interrupted`` with the last
    accepted iterate.
    """
    with stop_on_signal() as stop:
        return _solve_slsqp(nlp, options, progress, stop)


class _Stopped(Exception):
    """Raised from SLSQP's function evaluations to leave ``minimize`` once a stop is requested."""


def _solve_slsqp(nlp: NLP, options, progress, stop: StopRequest) -> SolverResult:
    from scipy.optimize import Bounds, minimize

    o = nlp.oracle
    opts, ignored = _slsqp_options(options or {})
    free = nlp.x_lower < nlp.x_upper
    x_full = np.clip(np.asarray(nlp.x0, dtype=float), nlp.x_lower, nlp.x_upper)

    def expand(z):
        x = x_full.copy()
        x[free] = z
        return x

    rows, cols = o.jacobian_structure()
    varying = np.zeros(len(nlp.g_lower), dtype=bool)
    varying[rows[free[cols]]] = True
    eq = varying & np.isfinite(nlp.g_lower) & (nlp.g_lower == nlp.g_upper)
    lo = varying & np.isfinite(nlp.g_lower) & ~eq
    hi = varying & np.isfinite(nlp.g_upper) & ~eq
    cache: dict[bytes, np.ndarray] = {}

    def g(z):
        if stop.requested:
            raise _Stopped
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = o.constraints(expand(z))
        return cache[key]

    constraints = []
    if eq.any():
        constraints.append({"type": "eq", "fun": lambda z: g(z)[eq] - nlp.g_lower[eq]})
    if lo.any() or hi.any():
        constraints.append({"type": "ineq", "fun": lambda z: np.concatenate([g(z)[lo] - nlp.g_lower[lo],
                                                                             nlp.g_upper[hi] - g(z)[hi]])})
    history: list[tuple[int, float, float]] = []

    def objective(z):
        if stop.requested:
            raise _Stopped
        return o.objective(expand(z))

    last = {"z": x_full[free].copy()}  # the last accepted iterate (kept when interrupted)

    def callback(zk):
        gk = g(zk)
        gaps = np.concatenate([[0.0], nlp.g_lower - gk, gk - nlp.g_upper])
        history.append((len(history) + 1, float(objective(zk)), float(np.max(gaps[np.isfinite(gaps)]))))
        last["z"] = np.array(zk, dtype=float)
        if progress is not None:
            progress(*history[-1])

    bounds = Bounds(nlp.x_lower[free], nlp.x_upper[free])
    start = time.perf_counter()
    try:
        res = minimize(objective, x_full[free], method="SLSQP", bounds=bounds,
                       constraints=constraints, options=opts, callback=callback)
    except _Stopped:
        res = None
    elapsed = time.perf_counter() - start
    if stop.requested:
        z = last["z"] if res is None else np.asarray(res.x)
        f = float(o.objective(expand(z)))
        raise _interrupted(stop, SolverResult(expand(z), Status.INTERRUPTED,
                                              f"interrupted by {_signal_name(stop)} after {len(history)} iterations",
                                              len(history), f, elapsed, "scipy-slsqp", history))
    if res.success:
        status = Status.OPTIMAL
    elif res.status == 9:
        status = Status.ITERATION_LIMIT
    elif res.status == 4:  # "Inequality constraints incompatible"
        status = Status.INFEASIBLE
    else:
        status = Status.ERROR
    message = str(res.message) + (f" (IPOPT-only options ignored: {', '.join(ignored)})" if ignored else "")
    return SolverResult(expand(np.asarray(res.x)), status, message, int(res.nit), float(res.fun),
                        elapsed, "scipy-slsqp", history)


_SLSQP_NATIVE = {"maxiter", "ftol", "eps", "disp", "iprint", "finite_diff_rel_step"}


def _slsqp_options(options: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """SLSQP options from a spec written for IPOPT: ``max_iter`` becomes ``maxiter``, SLSQP's own names
    pass, other IPOPT names (``tol``, ``mu_strategy``, ...) have no equivalent and are ignored (and
    reported), so ``--set solver.name=scipy-slsqp`` works on any spec."""
    opts: dict[str, Any] = {"maxiter": 500, "ftol": 1e-9}
    ignored = []
    for key, value in options.items():
        if key == "max_iter":
            opts["maxiter"] = int(value)
        elif key in _SLSQP_NATIVE:
            opts[key] = value
        else:
            ignored.append(key)
    return opts, ignored


class Ipopt(SolverPlugin):
    """IPOPT (interior point, via cyipopt) with the oracle's exact gradient, Jacobian and Hessian.

    ``solver.options`` are IPOPT options (https://coin-or.github.io/Ipopt/OPTIONS.html) over this route's
    defaults (``IPOPT_DEFAULTS``).
    """

    Params = PluginParams
    capabilities = SolverCapabilities(derivatives=True, exact_hessian=True, bounds=True, inequalities=True)

    def solve(self, nlp, options, progress=None):
        return solve_ipopt(nlp, options, progress)


class ScipySlsqp(SolverPlugin):
    """scipy SLSQP with finite-difference gradients and Jacobians (values-only oracle; the baseline route).

    ``solver.options``: ``max_iter`` and SLSQP's own names (maxiter, ftol, eps); other IPOPT names are ignored
    and listed in the result message.
    """

    Params = PluginParams
    capabilities = SolverCapabilities(derivatives=False, exact_hessian=False, bounds=True, inequalities=True)

    def solve(self, nlp, options, progress=None):
        return solve_slsqp(nlp, options, progress)


def solver_class(name: str) -> type[SolverPlugin]:
    """The registered solver plugin ``name`` (``PluginError`` with suggestions if unknown)."""
    from motionspec.registry import solvers

    return solvers.get(name)  # type: ignore[return-value]


def solver_capabilities(name: str) -> SolverCapabilities:
    """What the solver registered as ``name`` uses and handles."""
    return solver_class(name).capabilities


class _Routes(Mapping):
    """``SOLVERS[name](nlp, options, progress)``: the registered solver ``name`` as a function."""

    def __getitem__(self, name: str) -> Callable[..., SolverResult]:
        return solver_class(name)().solve

    def __iter__(self):
        from motionspec.registry import solvers

        return iter(solvers.names())

    def __len__(self) -> int:
        from motionspec.registry import solvers

        return len(solvers.names())


SOLVERS: Mapping[str, Callable[..., SolverResult]] = _Routes()
