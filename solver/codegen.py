"""C code of the NLP, generated once per node count, compiled with gcc and cached on disk.

IPOPT then loads the shared library by file name; function evaluations run about three times faster than in
CasADi's virtual machine (model.md). The file's name (solver/ipopt.py's library_path) covers everything the
generated code depends on, so a change of the model's source or of CasADi builds anew. Concurrent workers take a
file lock: one compiles, the others wait.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import casadi as ca

COMPILER_FLAGS = ["-O1", "-shared", "-fPIC"]  # -O1: compiles in seconds, runs within a few % of -O3


# What IPOPT's interface looks up in a compiled library (nlp_hess_l and nlp_jac_g are our own, from
# solver.phased_derivatives).
ORACLE_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_grad", "nlp_hess_l")


def cache_dir() -> Path:
    root = os.environ.get("STS_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "sts-optimizer")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def compiler_available() -> bool:
    return shutil.which(os.environ.get("CC", "gcc")) is not None


def compile_nlp(target: Path, build: Callable[[], tuple[dict[str, ca.MX], dict[str, object]]]) -> Path:
    """The NLP that `build()` gives (its dict and the nlpsol options that shape the code) as C code compiled to
    `target`; concurrent processes take a file lock: one compiles, the others wait."""
    lock_path = target.with_suffix(".lock")
    with open(lock_path, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if target.exists():  # another process built it while we waited
                return target
            nlp, options = build()
            generator = ca.nlpsol("sts_nlp", "ipopt", nlp, options)  # type: ignore[arg-type]
            with tempfile.TemporaryDirectory(dir=cache_dir()) as tmp:
                c_file = Path(tmp) / "sts_nlp.c"
                cwd = os.getcwd()
                os.chdir(tmp)
                try:
                    # generate_dependencies leaves out a custom hess_lag: emit every oracle function ourselves
                    gen = ca.CodeGenerator(c_file.name)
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
