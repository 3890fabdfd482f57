"""C code of the NLP, generated once per node count, compiled with gcc and cached on disk.

IPOPT then loads the shared library by file name; function evaluations run about three times faster than in
CasADi's virtual machine (model.md). The cache key covers everything the generated code depends on, so a
change
of the model's source or of CasADi builds anew. Concurrent workers take a file lock: one compiles, the
others wait.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from solver import derivatives, dynamics, problem

COMPILER_FLAGS = ["-O1", "-shared", "-fPIC"]  # -O1: compiles in seconds, runs within a few % of -O3


# What IPOPT's interface looks up in a compiled library (nlp_hess_l and nlp_jac_g are our own, from solver.derivatives).
ORACLE_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_grad", "nlp_hess_l")


def nlp_options(built: problem.BuiltProblem) -> dict[str, object]:
    """Options that shape the generated code: our own assembled Jacobian and Hessian of the Lagrangian."""
    n = built.num_intervals
    return {
        "hess_lag": derivatives.hessian_of_lagrangian(n),
        "jac_g": derivatives.jacobian_of_constraints(built.nlp, n),
    }


def cache_dir() -> Path:
    root = os.environ.get("STS_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "sts-optimizer")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def source_key(num_intervals: int) -> str:
    h = hashlib.sha256()
    for module in (derivatives, dynamics, problem):
        h.update(Path(module.__file__ or "").read_bytes())
    h.update(ca.CasadiMeta.version().encode())
    h.update(" ".join(COMPILER_FLAGS).encode())
    h.update(str(num_intervals).encode())
    return h.hexdigest()[:16]


def library_path(num_intervals: int) -> Path:
    return cache_dir() / f"sts_nlp_N{num_intervals}_{source_key(num_intervals)}.so"


def compiler_available() -> bool:
    return shutil.which(os.environ.get("CC", "gcc")) is not None


def ensure_compiled(num_intervals: int) -> Path | None:
    """Path of the compiled NLP for this node count, building it if needed; None without a C compiler."""
    target = library_path(num_intervals)
    if target.exists():
        return target
    if not compiler_available():
        return None
    lock_path = target.with_suffix(".lock")
    with open(lock_path, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if target.exists():  # another process built it while we waited
                return target
            built = problem.build_problem(num_intervals)
            generator = ca.nlpsol("sts_nlp", "ipopt", built.nlp, nlp_options(built))  # type: ignore[arg-type]
            with tempfile.TemporaryDirectory(dir=cache_dir()) as tmp:
                c_file = Path(tmp) / "sts_nlp.c"
                cwd = os.getcwd()
                os.chdir(tmp)
                try:
                    # generate_dependencies leaves out a custom hess_lag: emit every oracle function ourselves
                    gen = ca.CodeGenerator(c_file.name)
                    nlp = built.nlp
                    gen.add(
                        ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]], ["x", "p"], ["f", "g"])
                    )
                    for name in ORACLE_FUNCTIONS:
                        gen.add(generator.get_function(name))
                    gen.generate()
                finally:
                    os.chdir(cwd)
                so_tmp = Path(tmp) / "sts_nlp.so"
                subprocess.run(
                    [os.environ.get("CC", "gcc"), *COMPILER_FLAGS, str(c_file), "-o", str(so_tmp), "-lm"],
                    check=True,
                    capture_output=True,
                )
                os.replace(so_tmp, target)  # atomic: readers never see half a library
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return target
