"""The IPOPT interface: the options passed to it, its iteration callback, and the instances prepared once per
node count (cold and warm), reported from what was passed.

The options that change results (tolerance, iteration cap, initial barrier parameters) come from
solver/settings.py's SETTINGS, which enters every scenario id; the rest is fixed here.
"""

from __future__ import annotations

import glob
import hashlib
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from solver import codegen, dynamics, phased, phased_derivatives, problem
from solver.phased import PhasedProblem, build_phased, seated_intervals
from solver.settings import SETTINGS

ProgressFn = Callable[[dict[str, Any]], None]

# IPOPT's own wall-time cap, a backstop behind the per-solve deadline of the iteration callback.
IPOPT_WALL_CAP_S = 3600.0

_BASE_OPTIONS: dict[str, Any] = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": SETTINGS.tol,
    "ipopt.max_iter": SETTINGS.max_iter,
    "ipopt.linear_solver": "mumps",
    # MUMPS scaling off: about 30 % faster on this problem with the same iterates (model.md).
    "ipopt.mumps_scaling": 0,
    "ipopt.mumps_permuting_scaling": 0,
}
# Per instance, on top of the base: "cold" starts from a guess, "warm" from a coarser optimum or a seed (primal
# only: the phases' multipliers do not carry over between grids).
_INSTANCE_OPTIONS: dict[str, dict[str, Any]] = {
    "cold": {"ipopt.mu_init": SETTINGS.cold_mu_init},
    "warm": {"ipopt.mu_init": SETTINGS.warm_mu_init},
    # a re-solve from an optimum with its multipliers, for a nearby parameter (solver/sensitivity.py)
    "resolve": {
        "ipopt.warm_start_init_point": "yes",
        "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_mult_bound_push": 1e-9,
        "ipopt.mu_init": 1e-5,
    },
}
INSTANCES = tuple(_INSTANCE_OPTIONS)


def ipopt_version() -> str:
    libs = glob.glob(os.path.join(os.path.dirname(ca.__file__), "libipopt.so.*.*.*"))
    return libs[0].rsplit(".so.", 1)[1] if libs else "unknown"


class IterationListener(ca.Callback):
    """IPOPT iteration callback; forwards (objective, constraints) to whoever listens now and stops IPOPT at the
    solve's deadline, at the call's iteration budget, or when the listener asks to drop the start."""

    def __init__(self, name: str, nx: int, ng: int, np_: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        # called with (objective, g) at every iteration; a true answer stops IPOPT (the start is dropped)
        self.target: Callable[[float, np.ndarray], bool] | None = None
        self.deadline: float | None = None  # time.perf_counter() value past which IPOPT is asked to stop
        self.budget: int | None = None  # iterations this IPOPT call may take
        self.calls = 0
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        if n == "lam_p":
            return ca.Sparsity.dense(self.np_)
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[ca.DM]) -> list[ca.DM]:
        drop = False
        if self.target is not None:
            drop = bool(self.target(float(arg[1]), np.asarray(arg[2]).ravel()))
        # A nonzero return stops IPOPT (User_Requested_Stop): one time limit for the whole solve, without
        # rebuilding solvers per limit.
        self.calls += 1
        stop = self.deadline is not None and time.perf_counter() > self.deadline
        stop = stop or (self.budget is not None and self.calls > self.budget) or drop
        return [ca.DM(1 if stop else 0)]


@dataclass
class Prepared:
    """What is built once per node count: the two-phase problem and its IPOPT instances by kind (INSTANCES)."""

    problem: PhasedProblem
    instances: dict[str, ca.Function]
    listener: IterationListener
    compiled: bool
    prepare_s: float
    options: dict[str, dict[str, Any]] = field(default_factory=dict)  # per instance, as passed to nlpsol


_PREPARED: dict[int, Prepared] = {}


def library_path(prob: PhasedProblem) -> Path:
    """The compiled NLP of this grid; the name covers every source the generated code depends on."""
    h = hashlib.sha256()
    for module in (phased, phased_derivatives, dynamics, problem):
        h.update(Path(module.__file__ or "").read_bytes())
    h.update(ca.CasadiMeta.version().encode())
    h.update(" ".join(codegen.COMPILER_FLAGS).encode())
    # the built problem's own shape too: a process holding older code in memory then writes under another name
    h.update(f"{prob.num_intervals}/{prob.seated}/{prob.views.size}/{prob.nlp['g'].numel()}".encode())
    return codegen.cache_dir() / f"sts_phased_N{prob.num_intervals}_{h.hexdigest()[:16]}.so"


def prepare_grid(num_nodes: int, progress: ProgressFn | None = None) -> Prepared:
    """Build (or load the compiled) two-phase NLP for this node count; cached for the life of the process."""
    if num_nodes in _PREPARED:
        return _PREPARED[num_nodes]
    t0 = time.perf_counter()
    built = build_phased(num_nodes, seated_intervals(num_nodes, SETTINGS.seated_share))
    source: Any = built.nlp
    extra: dict[str, Any] = {}
    if codegen.compiler_available():
        target = library_path(built)
        if not target.exists() and progress is not None:
            progress({"activity": "compiling", "num_nodes": num_nodes, "iteration": 0})
        codegen.compile_nlp(target, lambda: (built.nlp, phased_derivatives.nlp_options(built)))
        source = str(target)
    else:
        extra = phased_derivatives.nlp_options(built)
    listener = IterationListener(
        f"listener{num_nodes}", built.views.size, built.rows.size, built.nlp["p"].numel()
    )
    base = dict(
        _BASE_OPTIONS, **{"ipopt.max_wall_time": IPOPT_WALL_CAP_S, "iteration_callback": listener}, **extra
    )
    options = {kind: dict(base, **own) for kind, own in _INSTANCE_OPTIONS.items()}
    instances = {
        kind: ca.nlpsol(f"sts_{kind}_{num_nodes}", "ipopt", source, options[kind]) for kind in INSTANCES
    }
    prepared = Prepared(
        built, instances, listener, isinstance(source, str), time.perf_counter() - t0, options
    )
    _PREPARED[num_nodes] = prepared
    return prepared


def ipopt_settings(num_nodes: int) -> dict[str, dict[str, Any]]:
    """The IPOPT options each instance (cold, warm) was created with: what was used, not a copy."""
    prepared = prepare_grid(num_nodes)
    return {
        kind: {k.removeprefix("ipopt."): v for k, v in opts.items() if k.startswith("ipopt.")}
        for kind, opts in prepared.options.items()
    }
