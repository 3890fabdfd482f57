"""The result of a solve, typed: what `Solution.result()` builds, the worker stores and the API serves.

Frozen pydantic models (pydantic only: no numerics, no web stack), field by field with units in names and
descriptions. `Result.to_dict()` is the stored and served JSON object (field order is the JSON's key order);
`Result.from_dict()` reads one back. Per-joint series are maps keyed by joint name in `joints` order (ankle, knee,
hip, lumbar, thoracic, neck); per-link ones by link name (solver/body.py LINKS). Series run over the N + 1 time
nodes (`time_s`). Sign conventions are in `conventions` (solver/solution.py states them too).
"""

from __future__ import annotations

import json
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

JointSeries = dict[str, list[float]]
JointValues = dict[str, float]


class _Frozen(BaseModel):
    # a field's description is the docstring under it (pydantic reads the source)
    model_config = ConfigDict(frozen=True, extra="forbid", use_attribute_docstrings=True)


class Conventions(_Frozen):
    """The sign conventions and the meaning of the force series, in words."""

    angle_deg: str = "anatomical, flexion positive (ankle: dorsiflexion positive)"
    torque_Nm: str = "extensor positive (ankle: plantarflexor positive)"
    link_angle_deg: str = "absolute from the vertical, top tilted forward positive"
    axes: str = "x forward, y up, origin at the ankle"
    forces: str = (
        "seat_force_N and grf_N at the time nodes are the forces the dynamics applied: the seat force "
        "at a node is the mean of the two adjacent intervals' midpoint forces (seat_force_interval_N, "
        "at the intervals' midpoint times), at the two ends the seat force at rest; grf_N is the links' "
        "momentum change by central differences plus the weight, less that seat force"
    )
    cop_x_m: str = "centre of pressure forward of the ankle, where the feet carry load (else null)"


class BodyParameters(_Frozen):
    """The segment parameters the solve used (de Leva 1996, scaled), per link in `links` order."""

    name: str
    """the body model: the paper's subject or a scaled de Leva body"""
    links: list[str]
    mass_kg: list[float]
    """segment masses, kg"""
    length_m: list[float]
    """segment lengths, m"""
    com_from_lower_joint_m: list[float]
    """centre of mass from the lower joint, m"""
    inertia_kgm2: list[float]
    """moment of inertia about the segment's centre of mass, kg m^2"""
    joint_stiffness_Nm_rad: list[float]
    """passive joint stiffness, N m/rad"""
    joint_damping_Nms_rad: list[float]
    """passive joint damping, N m s/rad"""
    feet_mass_kg: float
    """mass of both feet (fixed to the floor), kg"""
    total_mass_kg: float
    """total body mass, kg"""


class XY(_Frozen):
    """A planar vector series over the time nodes: x forward, y up."""

    x: list[float]
    y: list[float]


class IntervalForce(_Frozen):
    """The seat force the dynamics applied over each interval, at the intervals' midpoint times."""

    time_s: list[float]
    """midpoint times, s"""
    x: list[float]
    """forward component, N"""
    y: list[float]
    """vertical component, N"""


class JointPositions(_Frozen):
    """Joint points per time node (x[k][i], y[k][i]: node k, point `points[i]`), m, origin at the ankle."""

    x: list[list[float]]
    """forward coordinates, m"""
    y: list[list[float]]
    """vertical coordinates, m"""
    points: list[str]


class FootGeometry(_Frozen):
    """The base of support, m, x forward of the ankle."""

    length_m: float
    ankle_height_m: float
    heel_x_m: float
    toe_x_m: float


class Balance(_Frozen):
    """Whether the floor only pushed and the centre of pressure stayed under the foot, and by how much."""

    cop_constrained: bool
    """the scenario constrained the centre of pressure to the foot"""
    cop_within_foot: bool
    """the centre of pressure stayed within the foot (to 1 mm)"""
    cop_beyond_heel_max_m: float
    """largest distance behind the heel, m (0: never)"""
    cop_beyond_toe_max_m: float
    """largest distance ahead of the toe, m (0: never)"""
    min_vertical_grf_N: float
    """smallest vertical ground reaction force, N"""
    min_vertical_grf_bw: float
    """the same in body weights"""
    floor_friction_margin_min_N: float
    """smallest margin of the floor's friction, N: mu F_y - |F_x| (negative: it would slip)"""
    seat_friction_coefficient: float
    floor_friction_coefficient: float


class Unassisted(_Frozen):
    """The same scenario without the device: the person's peak torques and effort."""

    scenario_id: str
    person_peak_torque_Nm: JointValues
    """per joint peak |torque|, N m"""
    person_effort_N2m2s: float
    """integral of the summed squared torques, N^2 m^2 s"""
    person_effort_by_joint_N2m2s: JointValues
    """per joint, N^2 m^2 s"""


class Reduction(_Frozen):
    """How much the device takes off the person, % of the unassisted value."""

    person_peak_torque: JointValues
    """per joint peak |torque| reduction, %"""
    person_effort: float
    """effort reduction, %"""
    person_effort_by_joint: JointValues
    """per joint effort reduction, %"""


ABSENT_UNLESS_SET = ("limit_Nm", "saturated_pct", "unassisted", "reduction_pct")


class Assistance(_Frozen):
    """What an assistive device takes over (assisted scenarios only). `limit_Nm` and `saturated_pct` are there
    for a profile device only, `unassisted` and `reduction_pct` when the unassisted scenario was solved too."""

    kind: Literal["share", "profile", "mixed"]
    """share (a constant share of the joint torque), profile (a torque profile), or mixed"""
    kinds: dict[str, Literal["share", "profile"]]
    """the kind per assisted joint"""
    share_pct: JointValues
    """the share of the joint torque the device supplies, %"""
    device_torque_Nm: JointSeries
    """per assisted joint the device's torque as applied, N m"""
    person_torque_Nm: JointSeries
    """per joint the person's torque, N m (extensor positive)"""
    person_peak_torque_Nm: JointValues
    """per joint the person's peak |torque|, N m"""
    device_peak_torque_Nm: JointValues
    """per assisted joint the device's peak |torque|, N m"""
    person_effort_N2m2s: float
    """integral of the person's summed squared torques, N^2 m^2 s"""
    person_effort_by_joint_N2m2s: JointValues
    """per joint, N^2 m^2 s"""
    limit_Nm: JointValues | None = None
    """a profile device's torque limit per joint, N m"""
    saturated_pct: JointValues | None = None
    """share of the nodes at which the limit clipped the profile, %"""
    unassisted: Unassisted | None = None
    reduction_pct: Reduction | None = None


class PhaseEvent(_Frozen):
    t_s: float | None
    """time of the event, s (null: not reached)"""
    pct: float | None
    """the same in % of the movement"""


class Phases(_Frozen):
    """Phase events (docs/model.md): seat-off (the switch between the seated and the standing-up phase of the
    NLP), maximum ankle dorsiflexion after it, end of hip extension."""

    seat_off: PhaseEvent
    max_dorsiflexion: PhaseEvent
    end_of_extension: PhaseEvent
    seat_force_after_seat_off_max_N: float = 0.0
    """the largest vertical seat force after seat-off, N, upward: the model switches the seat off there, so 0"""


class JointPeaks(_Frozen):
    max_extensor_torque_Nm: float
    """largest torque, N m (extensor positive)"""
    max_flexor_torque_Nm: float
    """largest flexor torque, N m, as a positive number"""
    peak_abs_torque_Nm: float
    """peak |torque|, N m"""
    peak_abs_torque_Nm_per_kg: float
    """peak |torque| per kg of body mass, N m/kg"""
    peak_abs_velocity_deg_s: float
    """peak |angular velocity|, deg/s"""
    range_of_motion_deg: float
    """largest less smallest joint angle, deg"""


class Peaks(_Frozen):
    joints: dict[str, JointPeaks]
    """per joint"""
    grf_vertical_max_N: float
    """peak vertical ground reaction force, N"""
    grf_vertical_max_bw: float
    """the same in body weights"""
    seat_force_max_N: float
    """peak vertical seat force, N"""
    trunk_flexion_max_deg: float
    """peak absolute trunk flexion, deg"""


class TorqueLimit(_Frozen):
    """The person's torque bounds at a joint, extensor positive."""

    max_Nm: float
    """the largest extensor torque, N m"""
    min_Nm: float
    """the largest flexor torque, N m (negative)"""


class ChosenStart(_Frozen):
    """The start the answer descends from, structured (not 'name@level')."""

    start: str
    """the start on the coarse grid (or 'neighbour' for a study's warm start)"""
    num_nodes: int
    """the grid it was last solved on"""
    iterations: int
    """IPOPT iterations of its lineage"""


class Basin(_Frozen):
    """An optimum the strategy reached on one grid."""

    start: str
    """the start of the scan (or atlas point, or seed) it descends from"""
    run: str = ""
    """this run: the start on the coarse grid, `<start>@N` refined on N nodes, `<start>@N/so<k>` a probe of the
    seat-off line search that put seat-off on node k ("" in results stored before the field existed)"""
    num_nodes: int
    objective: float
    converged: bool
    iterations: int
    seat_off_pct: float | None
    """seat-off of this optimum, % of the movement"""
    chosen: bool


class AtlasNeighbour(_Frozen):
    index: int
    """the atlas point's index"""
    distance: float
    """its distance in unit coordinates"""


class Strategy(_Frozen):
    """How the answer was found: the starts, the chosen one, and every optimum reached."""

    starts: list[str]
    """every run, 'name' on the coarse grid, 'name@N' refined on N nodes"""
    chosen_start: str
    chosen: ChosenStart
    contact_widths_m: list[float]
    """the contact smoothing widths of the chosen run, m"""
    objectives: dict[str, float]
    """objective per run"""
    converged: dict[str, bool]
    """convergence per run"""
    objective_spread: float
    """relative spread of the coarse grid's converged objectives"""
    basins: list[Basin]
    path: str
    """how the coarse grid was started: atlas (the nearest atlas points), atlas_far (the nearest points beyond
    the atlas radius, and a walk from the nearest), cold, cold_after_atlas, neighbour, cold_after_neighbour or
    dense"""
    atlas_neighbours: list[AtlasNeighbour]
    """the atlas points tried"""
    seat_off_hint_pct: float | None = None
    """where the seat-off line search began, % of the movement: the seat-off that the atlas point of the chosen
    lineage reached on its own scenario (stored in the atlas); null: it began at the refined optimum's own"""


class Stage(_Frozen):
    """One IPOPT run of one start at one contact width."""

    start: str
    """the run it belongs to ('name' on the coarse grid, 'name@N' refined on N nodes)"""
    contact_width_m: float
    """the contact smoothing width, m"""
    status: str
    """IPOPT's return status"""
    success: bool
    iterations: int
    """IPOPT iterations"""
    objective: float
    wall_s: float
    """wall time, s"""


class SolverFacts(_Frozen):
    status: str
    """IPOPT's return status of the chosen answer's last stage"""
    success: bool
    iterations: int
    """IPOPT iterations of the whole solve: every stage of every start"""
    iterations_chosen: int
    """IPOPT iterations of the chosen answer's lineage"""
    iterations_all_starts: int
    """the same as iterations"""
    objective: float
    """the chosen answer's objective"""
    max_dynamics_residual_Nm: float
    """largest discrete dynamics residual, N m"""
    wall_time_s: float
    """wall time of the solve, s"""
    compiled: bool
    """whether this solve compiled the problem's C code first"""
    strategy: Strategy
    stages: list[Stage]
    package_version: str
    casadi_version: str
    ipopt_version: str
    model_version: str
    settings: dict[str, Any]
    """the solver settings hashed into every id (solver/version.py)"""
    ipopt_options: dict[str, dict[str, Any]]
    """the IPOPT options per instance kind"""
    iterations_total: int | None = None
    """every IPOPT iteration the worker saw reported (an abandoned warm start too)"""


class WarmStart(_Frozen):
    """A study point's warm start from a neighbour's optimum."""

    seed_id: str
    """the neighbour's solve id"""
    used: bool
    """whether the answer descends from the warm start"""
    reason: str | None
    """why it was not used (null when it was, or not yet decided)"""


# A torque within 0.2 % (or 0.1 N m) of its limit sits at it (IPOPT keeps bounds to about 1e-8; the band only
# absorbs the rounding of the exported series).
AT_LIMIT_REL = 2e-3
AT_LIMIT_ABS_NM = 0.1
AT_LIMIT_REL_AVAILABLE = 0.03  # against the strength at a node's angle and speed (solver/person.py)
# The anatomical names of a joint's (extensor, flexor) directions where they are not those words.
DIRECTION_NAMES: dict[str, tuple[str, str]] = {"ankle": ("plantarflexor", "dorsiflexor")}


class TorqueAtLimit(_Frozen):
    """Where a person's joint torque sits at one of its limits (read from the result, never stored)."""

    joint: str
    side: Literal["extensor", "flexor"]
    """which limit: extensor (the largest positive torque) or flexor (ankle: plantarflexor or dorsiflexor)"""
    limit_Nm: float
    """the limit's magnitude, N m (both legs)"""
    share_pct: float
    """share of the time nodes at the limit, %"""
    seconds: float
    """those nodes times the time step, s"""
    start_pct: float
    """first node at the limit, % of the movement"""
    end_pct: float
    """last node at the limit, % of the movement"""

    @property
    def side_name(self) -> str:
        """The side as a clinician names it (ankle: plantarflexor or dorsiflexor)."""
        return DIRECTION_NAMES.get(self.joint, ("extensor", "flexor"))[self.side == "flexor"]


class Result(_Frozen):
    """A finished solve."""

    scenario: dict[str, Any]
    """the canonical scenario: defaults filled in, floats in one format"""
    scenario_id: str
    """sha256 of the canonical scenario, model version and solver settings"""
    conventions: Conventions = Conventions()
    body: BodyParameters
    time_s: list[float]
    """time of each node, s"""
    time_pct: list[float]
    """time of each node, % of the movement"""
    joints: list[str]
    """the joints, in order: the keys of every per-joint map"""
    angle_deg: JointSeries
    """joint angles, deg: anatomical, flexion positive (ankle: dorsiflexion positive)"""
    angle_names: dict[str, str]
    """each joint's angle by name, e.g. ankle_dorsiflexion"""
    angular_velocity_deg_s: JointSeries
    """joint angular velocities, deg/s, flexion positive"""
    torque_Nm: JointSeries
    """joint torques, N m: extensor positive (ankle: plantarflexor positive)"""
    torque_Nm_per_kg: JointSeries
    """joint torques per kg of body mass, N m/kg"""
    link_angle_deg: JointSeries
    """per link, absolute angle from the vertical, deg, top tilted forward positive"""
    trunk_flexion_deg: list[float]
    """hip-to-neck line from the vertical, deg, forward positive"""
    joint_positions_m: JointPositions
    com_m: XY
    """centre of mass, m"""
    seat_force_N: XY
    """seat force on the body at the nodes, N"""
    seat_force_bw: XY
    """the same in body weights"""
    grf_N: XY
    """ground reaction force at the nodes, N"""
    grf_bw: XY
    """the same in body weights"""
    seat_force_interval_N: IntervalForce
    cop_x_m: list[float | None]
    """centre of pressure forward of the ankle, m; null where the feet carry no load"""
    foot: FootGeometry
    balance: Balance
    body_weight_N: float
    """total mass times g, N"""
    assistance: Assistance | None = None
    """what the device takes over; null when unassisted"""
    phases: Phases
    peaks: Peaks
    torque_limits_Nm: dict[str, TorqueLimit]
    """the person's torque limits per joint: isometric, at the joint's best angle, both legs at the ankle, knee and
    hip (extensor positive)"""
    torque_available_Nm: dict[str, dict[str, list[float]]] | None = None
    """the person's strength at each node's angle and speed, per joint and side ("extensor", "flexor"), N m, both
    legs at the ankle, knee and hip, positive: what the model holds the person's torque within (null: the paper
    variant, whose limits are torque_limits_Nm at any angle and speed)"""
    strength_used_pct: dict[str, float] | None = None
    """per joint, the largest share of the available strength (torque_available_Nm) the person's torque used, %"""
    solver: SolverFacts
    solve_id: str | None = None
    """the id it is stored under: the scenario id, or (a study point warm-started from a neighbour) a seeded solve id"""
    warm_start: WarmStart | None = None
    """a study point's warm start; null otherwise"""
    label: str | None = None
    """the requesting client's label (never stored with the result)"""

    def attach(
        self, *, solve_id: str, warm_start: WarmStart | None = None, iterations_total: int | None = None
    ) -> Result:
        """This result with the worker's facts: the id it is stored under, a study point's warm start, and
        every IPOPT iteration of the solve (None: not counted)."""
        update: dict[str, Any] = {"solve_id": solve_id, "warm_start": warm_start}
        if iterations_total is not None:
            update["solver"] = self.solver.model_copy(update={"iterations_total": iterations_total})
        return self.model_copy(update=update)

    def torque_at_limits(self) -> list[TorqueAtLimit]:
        """Per joint and side, the nodes where the person's own torque (a device's share taken off) sits at its
        limit; empty when none does or the result does not record its limits."""
        person = (self.assistance.person_torque_Nm if self.assistance else None) or self.torque_Nm
        pct, t = self.time_pct, self.time_s
        step = (t[-1] - t[0]) / max(1, len(t) - 1)
        out = []
        for joint, lim in self.torque_limits_Nm.items():
            for side, constant in (("extensor", lim.max_Nm), ("flexor", lim.min_Nm)):
                sign = 1.0 if side == "extensor" else -1.0
                available = (self.torque_available_Nm or {}).get(joint, {}).get(side)
                bounds = [sign * a for a in available] if available else [constant] * len(pct)
                # the strength at a node's angle and speed is the NLP's at the intervals' midpoints: a wider band
                rel = AT_LIMIT_REL if not available else AT_LIMIT_REL_AVAILABLE
                at = [
                    i
                    for i, (v, b) in enumerate(zip(person[joint], bounds, strict=True))
                    if abs(v - b) <= max(AT_LIMIT_ABS_NM, rel * abs(b))
                ]
                if at:
                    out.append(
                        TorqueAtLimit(
                            joint=joint,
                            side=side,
                            limit_Nm=min(abs(bounds[i]) for i in at),
                            share_pct=100.0 * len(at) / len(pct),
                            seconds=len(at) * step,
                            start_pct=pct[at[0]],
                            end_pct=pct[at[-1]],
                        )
                    )
        return out

    def to_dict(self, *, label: bool = True) -> dict[str, Any]:
        """The JSON object: every field, in order; an assistance block leaves out what it does not have
        (ABSENT_UNLESS_SET). `label=False`: without `label`, as the worker stores it (app/labels.py)."""
        out = self.model_dump(exclude=None if label else {"label"})
        if out["assistance"] is not None:
            for key in ABSENT_UNLESS_SET:
                if out["assistance"][key] is None:
                    del out["assistance"][key]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Result:
        return cls.model_validate(data)

    @classmethod
    def from_json(cls, raw: str | bytes) -> Result:
        """A stored result, read with Python's json: it accepts the lone surrogate escapes that pydantic's own JSON
        parser refuses (a result stored before the label rule may still carry its first submitter's label)."""
        return cls.model_validate(json.loads(raw))
