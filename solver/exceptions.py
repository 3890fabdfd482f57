"""The solver's exceptions, flat."""


class SolverError(Exception):
    """Base of every error the solver raises on purpose."""


class SolveFailed(SolverError):
    """No start converged, the problem was infeasible, or the time limit was reached.

    kind: "infeasible", "did_not_converge" or "timed_out"; solver_status keeps IPOPT's own status text.
    """

    def __init__(self, kind: str, message: str, solver_status: str | None = None) -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message
        self.solver_status = solver_status

    def as_dict(self) -> dict[str, str | None]:
        return {"kind": self.kind, "message": self.message, "solver_status": self.solver_status}
