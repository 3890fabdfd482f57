"""A person's strength: the largest voluntary torque of each joint's extensors and flexors as a function of the
joint's angle and angular velocity, scaled to the body, by sex and age group (tracker issue 23).

Importing this module needs numpy only. Every function that takes angles or velocities also takes `xp`, the
module whose functions it calls: numpy (the default) for numbers and arrays, or casadi for SX/MX symbols (only
cos, sqrt, fmin and fmax are used, which both modules spell alike), so the NLP can bound u with the same
expressions the reports print.

The form (Anderson, Madigan and Nussbaum 2007, J Biomech 40:3105, "Maximum voluntary joint torque as a function of
joint angle and angular velocity: model development and application to the lower limb"), per leg:

    T(theta, w) = C1 * m * g * h * cos(C2 * (theta - C3)) * f(w)

    f(w) = (2 C4 C5 + w (C5 - 3 C4)) / (2 C4 C5 + w (2 C5 - 4 C4))          w >= 0 (concentric)
    f(w) = E - (E - 1) * a / (a - w),  E = 1.1 + 0.2 C6,                    w <  0 (eccentric)
           a = (E - 1) * 2 C4 C5 / (C5 - C4)   (the slope of the concentric branch at 0: f is C1-smooth)

m body mass (kg), h height (m), g = 9.81 m/s^2: C1 is the peak isometric torque over body weight times height,
the paper's normalization (as RBDL applies it). C4 and C5 are the concentric velocities at which the torque falls to
75 % and 50 % of isometric (the form gives f(C4) = 3/4, f(C5) = 1/2 exactly). w is the velocity of the muscles'
shortening, rad/s: positive concentric. The eccentric branch is ours (docs/strength.md): the published one could not
be read and the two readings of it found in code disagree (one has a pole at a few rad/s, the other makes
eccentric weaker than isometric); E is RBDL's reading of C6 (1.1 to 1.4 times isometric), a matches the slopes.

Angles and velocities (the model's anatomical ones, rad and rad/s, flexion positive; dorsiflexion at the ankle):
Anderson's angles are ankle dorsiflexion (0 = foot perpendicular to the shank), knee flexion (0 = full extension)
and hip flexion (0 = thigh in line with the trunk), flexion positive, which are the model's: no offset or sign. An
extensor (the ankle's plantarflexors included) shortens when its joint's flexion decreases, so its concentric
velocity is w = -d(theta)/dt; a flexor's is w = +d(theta)/dt. `max_torque_per_leg_Nm` takes d(theta)/dt and turns it.

The trunk (lumbar, thoracic) and the neck have no such table: their torque is angle independent (C2 = 0) with a
peak per kg from the literature and the velocity factor of the same person's hip extensors (flexors), see
`TRUNK_NECK_SOURCES`. A floor of FLOOR_SHARE of the isometric peak keeps every bound positive, reached smoothly.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

Sex = Literal["male", "female"]
AgeGroup = Literal["young", "middle", "older"]
Direction = Literal["extensor", "flexor"]

SEXES: tuple[Sex, ...] = ("male", "female")
AGE_GROUPS: tuple[AgeGroup, ...] = ("young", "middle", "older")
DIRECTIONS: tuple[Direction, ...] = ("extensor", "flexor")
# The model's joints, bottom to top (solver.body.JOINTS; repeated here so this module stays numpy-only).
JOINTS = ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")
LOWER_LIMB = ("ankle", "knee", "hip")
# How many of each joint the model's one joint stands for: the legs are summed, the trunk and neck are single.
LEGS = {"ankle": 2, "knee": 2, "hip": 2, "lumbar": 1, "thoracic": 1, "neck": 1}
# u -> extensor-positive torque (solver.conditions.EXTENSOR_SIGN): ankle plantarflexion = -u1, knee extension = +u2,
# hip, trunk and neck extension = -u.
U_EXTENSOR_SIGN = (-1.0, 1.0, -1.0, -1.0, -1.0, -1.0)
# Anderson's age groups (RBDL's description of the data set: 18-25, 55-65, over 65 years).
AGE_RANGES: dict[AgeGroup, str] = {"young": "18-25", "middle": "55-65", "older": "over 65"}

GRAVITY_M_S2 = 9.81  # the paper's (RBDL notes the normalization must use 9.81 whatever the model's gravity)
# Heights used when none is given (our choice: typical adult statures, R): C1 scales with m g h.
REFERENCE_HEIGHT_M: dict[Sex, float] = {"male": 1.75, "female": 1.62}
FLOOR_SHARE = 0.05  # the available torque never falls below 5 % of the isometric peak (bounds stay positive)
SMOOTHING = (
    0.01  # width of the smooth max(., 0) of the angle and velocity factors and of the floor (share of peak)
)
DEG = np.pi / 180.0

ANDERSON_2007 = (
    "Anderson, Madigan, Nussbaum 2007, J Biomech 40:3105, Table 3 (mean), as transcribed in RBDL "
    "(rbdl-orb addons/muscle/Millard2016TorqueMuscle.cc, Anderson2007Table3Mean; copy read in "
    "robomechanics/quad-sdk external/rbdl-orb); knee extensors of young men also in an independent MATLAB file"
)


@dataclass(frozen=True)
class TorqueCoefficients:
    """One joint's one direction for one sex and age group, in the model's angles.

    | field | unit | meaning                                                                   |
    |-------|------|---------------------------------------------------------------------------|
    | c1    | 1    | peak isometric torque per leg / (body mass * g * height)                  |
    | c2    | 1/rad| width of the cosine torque-angle relationship (0: angle independent)      |
    | c3    | rad  | angle of the peak (dorsiflexion, knee flexion, hip flexion; 0 for trunk)  |
    | c4    | rad/s| concentric velocity at which the torque falls to 75 % of isometric        |
    | c5    | rad/s| concentric velocity at which it falls to 50 %                             |
    | c6    | s/rad| Anderson's eccentric coefficient; here it sets the eccentric plateau E    |
    """

    c1: float
    c2: float
    c3: float
    c4: float
    c5: float
    c6: float
    source: str
    confidence: str  # E/S/C/D/R as in ../shared/spec/literature.md

    def __post_init__(self) -> None:
        if not (0.0 < self.c4 < self.c5):
            raise ValueError(f"need 0 < C4 < C5, got {self.c4}, {self.c5}")
        if 2.0 * self.c5 - 4.0 * self.c4 <= 0.0:  # the concentric branch would have a pole at a finite speed
            raise ValueError(f"need 2 C5 - 4 C4 > 0, got {self.c4}, {self.c5}")

    @property
    def eccentric_plateau(self) -> float:
        """E: the eccentric torque's limit over isometric, 1.1 + 0.2 C6 (RBDL's reading of C6)."""
        return 1.1 + 0.2 * self.c6

    @property
    def eccentric_scale_rad_s(self) -> float:
        """a: the eccentric branch's velocity scale, chosen so f's slope is continuous at 0."""
        return (self.eccentric_plateau - 1.0) * 2.0 * self.c4 * self.c5 / (self.c5 - self.c4)

    def peak_Nm_per_kg(self, height_m: float) -> float:
        """Isometric peak per leg per kg of body mass at the best angle, N m/kg."""
        return self.c1 * GRAVITY_M_S2 * height_m


@dataclass(frozen=True)
class StrengthNorm:
    """The strength of the typical person of one sex and age group: joint -> direction -> coefficients."""

    sex: Sex
    age_group: AgeGroup
    age_range: str
    coefficients: Mapping[tuple[str, Direction], TorqueCoefficients]

    def __getitem__(self, key: tuple[str, Direction]) -> TorqueCoefficients:
        return self.coefficients[key]


# --- Anderson 2007, Table 3, mean values: (joint, direction, sex, age) -> (C1, C2, C3, C4, C5, C6).
# Transcribed from RBDL's table (see ANDERSON_2007), rows in the paper's order; confidence C. Angles in rad.
_ANDERSON_TABLE3: dict[
    tuple[str, Direction, Sex, AgeGroup], tuple[float, float, float, float, float, float]
] = {
    ("hip", "extensor", "male", "young"): (0.161, 0.958, 0.932, 1.578, 3.190, 0.242),
    ("hip", "extensor", "female", "young"): (0.181, 0.697, 1.242, 1.567, 3.164, 0.164),
    ("hip", "extensor", "male", "middle"): (0.171, 0.922, 1.176, 1.601, 3.236, 0.320),
    ("hip", "extensor", "female", "middle"): (0.140, 0.830, 1.241, 1.444, 2.919, 0.317),
    ("hip", "extensor", "male", "older"): (0.144, 0.896, 1.125, 1.561, 3.152, 0.477),
    ("hip", "extensor", "female", "older"): (0.138, 0.707, 1.542, 1.613, 3.256, 0.360),
    ("hip", "flexor", "male", "young"): (0.113, 0.738, -0.214, 2.095, 4.267, 0.218),
    ("hip", "flexor", "female", "young"): (0.127, 0.650, -0.350, 2.136, 4.349, 0.156),
    ("hip", "flexor", "male", "middle"): (0.107, 0.712, -0.192, 2.038, 4.145, 0.206),
    ("hip", "flexor", "female", "middle"): (0.091, 0.812, -0.196, 2.145, 4.366, 0.186),
    ("hip", "flexor", "male", "older"): (0.101, 0.762, -0.269, 1.875, 3.819, 0.296),
    ("hip", "flexor", "female", "older"): (0.081, 0.625, -0.422, 2.084, 4.245, 0.196),
    ("knee", "extensor", "male", "young"): (0.163, 1.258, 1.133, 1.517, 3.952, 0.095),
    ("knee", "extensor", "female", "young"): (0.159, 1.187, 1.274, 1.393, 3.623, 0.173),
    ("knee", "extensor", "male", "middle"): (0.156, 1.225, 1.173, 1.518, 3.954, 0.266),
    ("knee", "extensor", "female", "middle"): (0.128, 1.286, 1.141, 1.332, 3.469, 0.233),
    ("knee", "extensor", "male", "older"): (0.137, 1.310, 1.067, 1.141, 3.152, 0.386),
    ("knee", "extensor", "female", "older"): (0.124, 1.347, 1.140, 1.066, 2.855, 0.464),
    ("knee", "flexor", "male", "young"): (0.087, 0.869, 0.522, 2.008, 5.233, 0.304),
    ("knee", "flexor", "female", "young"): (0.080, 0.873, 0.635, 1.698, 4.412, 0.175),
    ("knee", "flexor", "male", "middle"): (0.081, 0.986, 0.523, 1.830, 4.777, 0.230),
    ("knee", "flexor", "female", "middle"): (0.060, 0.967, 0.402, 1.693, 4.410, 0.349),
    ("knee", "flexor", "male", "older"): (0.069, 0.838, 0.437, 1.718, 4.476, 0.414),
    ("knee", "flexor", "female", "older"): (0.060, 0.897, 0.445, 1.121, 2.922, 0.389),
    ("ankle", "extensor", "male", "young"): (0.095, 1.391, 0.408, 0.987, 3.558, 0.295),
    ("ankle", "extensor", "female", "young"): (0.104, 1.399, 0.424, 0.862, 3.109, 0.189),
    ("ankle", "extensor", "male", "middle"): (0.114, 1.444, 0.551, 0.593, 2.128, 0.350),
    ("ankle", "extensor", "female", "middle"): (0.093, 1.504, 0.381, 0.860, 3.126, 0.349),
    ("ankle", "extensor", "male", "older"): (0.106, 1.465, 0.498, 0.490, 1.767, 0.571),
    ("ankle", "extensor", "female", "older"): (0.125, 1.299, 0.580, 0.587, 1.819, 0.348),
    ("ankle", "flexor", "male", "young"): (0.033, 1.510, -0.187, 0.699, 1.940, 0.828),
    ("ankle", "flexor", "female", "young"): (0.027, 1.079, -0.302, 0.864, 2.399, 0.771),
    ("ankle", "flexor", "male", "middle"): (0.028, 1.293, -0.284, 0.634, 1.759, 0.999),
    ("ankle", "flexor", "female", "middle"): (0.024, 1.308, -0.254, 0.596, 1.654, 1.006),
    ("ankle", "flexor", "male", "older"): (0.029, 1.419, -0.174, 0.561, 1.558, 1.198),
    ("ankle", "flexor", "female", "older"): (0.022, 1.096, -0.369, 0.458, 1.242, 1.401),
}

# --- The trunk and the neck: the young man's isometric peak, the flexors' share of it, and how sex and age scale
# it. Angle independent; the velocity factor is the same person's hip extensors' (flexors') (D).
TRUNK_EXTENSOR_NM_PER_KG_YOUNG_MALE = 3.5  # R: isometric trunk extension of young men, roughly 3-4 N m/kg
TRUNK_FLEXOR_SHARE = (
    1.0 / 1.3
)  # S: extension/flexion 1.3:1 upright (Beimborn and Morrissey 1988, as RBDL quotes)
NECK_EXTENSOR_NM_YOUNG_MALE = 30.0  # R: isometric neck extension of young men roughly 20-40 N m ...
NECK_REFERENCE_BODY = (75.0, 1.75)  # ... taken at 75 kg and 1.75 m (our choice) to turn it into C1
NECK_FLEXOR_SHARE = (
    1.0 / 1.7
)  # E: extension-flexion ratio about 1.7 to 1 in men and women (Jordan et al. 1999,
# Spine 24:1343, abstract)
TRUNK_NECK_SOURCES = {
    "lumbar": "extension 3.5 N m/kg in young men (R, the 3-4 N m/kg usually quoted); flexion 1/1.3 of it "
    "(S: Beimborn and Morrissey 1988 via RBDL's Millard2016TorqueMuscle notes); scaled by m g h (normalizing by "
    "height x body weight removes most of the sex difference in trunk strength, posture-dependent trunk strength "
    "study of 10 men and 10 women, abstract, E); sex and age ratios from Anderson 2007 (D)",
    "neck": "extension 30 N m in a young man of 75 kg and 1.75 m (R); flexion 1/1.7 of it (E, Jordan et al. 1999); "
    "sex and age ratios from Anderson 2007 (D)",
}


def _anderson_ratio(sex: Sex, age_group: AgeGroup) -> float:
    """The mean over Anderson's six lower-limb exertions of C1(sex, age) / C1(male, young): how the trunk and the
    neck are scaled by sex and age (D)."""
    ratios = [
        _ANDERSON_TABLE3[(joint, direction, sex, age_group)][0]
        / _ANDERSON_TABLE3[(joint, direction, "male", "young")][0]
        for joint in LOWER_LIMB
        for direction in DIRECTIONS
    ]
    return float(np.mean(ratios))


def _build_norm(sex: Sex, age_group: AgeGroup) -> StrengthNorm:
    coefficients: dict[tuple[str, Direction], TorqueCoefficients] = {}
    for (joint, direction, s, a), c in _ANDERSON_TABLE3.items():
        if (s, a) == (sex, age_group):
            coefficients[(joint, direction)] = TorqueCoefficients(*c, source=ANDERSON_2007, confidence="C")
    ratio = _anderson_ratio(sex, age_group)
    trunk_c1 = TRUNK_EXTENSOR_NM_PER_KG_YOUNG_MALE / (GRAVITY_M_S2 * REFERENCE_HEIGHT_M["male"])
    neck_mass, neck_height = NECK_REFERENCE_BODY
    neck_c1 = NECK_EXTENSOR_NM_YOUNG_MALE / (neck_mass * GRAVITY_M_S2 * neck_height)
    for joint, c1, flexor_share, source in (
        ("lumbar", trunk_c1, TRUNK_FLEXOR_SHARE, TRUNK_NECK_SOURCES["lumbar"]),
        (
            "thoracic",
            trunk_c1,
            TRUNK_FLEXOR_SHARE,
            TRUNK_NECK_SOURCES["lumbar"] + "; the thoracic joint as the lumbar",
        ),
        ("neck", neck_c1, NECK_FLEXOR_SHARE, TRUNK_NECK_SOURCES["neck"]),
    ):
        for direction, share in (("extensor", 1.0), ("flexor", flexor_share)):
            hip = coefficients[("hip", direction)]
            coefficients[(joint, direction)] = TorqueCoefficients(
                c1 * share * ratio, 0.0, 0.0, hip.c4, hip.c5, hip.c6, source=source, confidence="D"
            )
    return StrengthNorm(sex, age_group, AGE_RANGES[age_group], MappingProxyType(coefficients))


STRENGTH_NORMS: Mapping[tuple[Sex, AgeGroup], StrengthNorm] = MappingProxyType(
    {(sex, age): _build_norm(sex, age) for sex in SEXES for age in AGE_GROUPS}
)


def age_group_for(age_years: float) -> AgeGroup:
    """Our mapping of an age onto Anderson's groups (18-25, 55-65, over 65): under 40 young, 40 to 64 middle, 65 and
    over older (the groups' gaps are split, D)."""
    if age_years < 40.0:
        return "young"
    return "middle" if age_years < 65.0 else "older"


def coefficients(
    joint: str, direction: Direction, sex: Sex = "male", age_group: AgeGroup = "young"
) -> TorqueCoefficients:
    try:
        return STRENGTH_NORMS[(sex, age_group)][(joint, direction)]
    except KeyError:
        raise KeyError(f"no strength norm for {joint} {direction}, {sex}, {age_group}") from None


# --- the factors, for numbers or symbols


def smooth_positive(x: Any, width: float = SMOOTHING, xp: Any = np) -> Any:
    """max(x, 0) made smooth: (x + sqrt(x^2 + width^2)) / 2, always > 0 and within width/2 of max(x, 0)."""
    return 0.5 * (x + xp.sqrt(x * x + width * width))


def angle_factor(c: Any, angle_rad: Any, xp: Any = np) -> Any:
    """cos(C2 (theta - C3)): 1 at the best angle. Over the model's angle bounds |C2 (theta - C3)| < pi for every
    norm (tested), so the cosine never wraps round to a second maximum."""
    return xp.cos(c.c2 * (angle_rad - c.c3))


def velocity_factor(c: Any, shortening_rad_s: Any, xp: Any = np) -> Any:
    """f(w), w the muscles' shortening velocity (positive concentric): Anderson's concentric branch for w >= 0, the
    C1-continuous eccentric branch for w < 0. Each branch sees only its own half of w, so neither meets its pole."""
    w_con = xp.fmax(shortening_rad_s, 0.0)
    w_ecc = xp.fmin(shortening_rad_s, 0.0)
    k = 2.0 * c.c4 * c.c5
    concentric = (k + w_con * (c.c5 - 3.0 * c.c4)) / (k + w_con * (2.0 * c.c5 - 4.0 * c.c4))
    e, a = c.eccentric_plateau, c.eccentric_scale_rad_s
    eccentric = e - (e - 1.0) * a / (a - w_ecc)
    return concentric * eccentric  # one of the two is exactly 1


def available_share(c: Any, angle_rad: Any, shortening_rad_s: Any, xp: Any = np) -> Any:
    """The available torque as a share of the isometric peak: the two factors, each kept positive, never below
    FLOOR_SHARE (smoothly). `c` is a TorqueCoefficients or anything with its attributes (c2..c5,
    eccentric_plateau, eccentric_scale_rad_s), such as the NLP's symbolic parameters (solver/dynamics.py)."""
    af = smooth_positive(angle_factor(c, angle_rad, xp), xp=xp)
    vf = smooth_positive(velocity_factor(c, shortening_rad_s, xp), xp=xp)
    return FLOOR_SHARE + smooth_positive(af * vf - FLOOR_SHARE, xp=xp)


def shortening_velocity(direction: Direction, velocity_rad_s: Any) -> Any:
    """The muscles' shortening velocity from d(theta)/dt (flexion positive): -dtheta/dt for an extensor, +dtheta/dt
    for a flexor."""
    return -velocity_rad_s if direction == "extensor" else velocity_rad_s


def _height(sex: Sex, height_m: float | None) -> float:
    return REFERENCE_HEIGHT_M[sex] if height_m is None else float(height_m)


def isometric_peak_Nm_per_kg(
    joint: str,
    direction: Direction,
    sex: Sex = "male",
    age_group: AgeGroup = "young",
    height_m: float | None = None,
) -> float:
    """The isometric peak per leg (per joint for the trunk and neck) at the best angle, N m per kg of body mass."""
    return coefficients(joint, direction, sex, age_group).peak_Nm_per_kg(_height(sex, height_m))


def max_torque_per_leg_Nm(
    joint: str,
    direction: Direction,
    angle_rad: Any,
    velocity_rad_s: Any,
    body_mass_kg: float,
    sex: Sex = "male",
    age_group: AgeGroup = "young",
    xp: Any = np,
    height_m: float | None = None,
) -> Any:
    """The largest voluntary torque of one leg's (or the trunk's, the neck's) extensors or flexors, N m, >= 0.

    angle_rad: the model's anatomical angle (dorsiflexion, knee, hip, lumbar, thoracic, neck flexion); velocity_rad_s:
    its rate, flexion positive. Numbers, numpy arrays (elementwise) or, with xp=casadi, SX/MX expressions. Smooth
    (C1) in both; at least FLOOR_SHARE of the isometric peak.
    """
    c = coefficients(joint, direction, sex, age_group)
    peak = c.c1 * body_mass_kg * GRAVITY_M_S2 * _height(sex, height_m)
    return peak * available_share(c, angle_rad, shortening_velocity(direction, velocity_rad_s), xp)


def _row(a: Any, i: int) -> Any:
    return a[i] if isinstance(a, np.ndarray) else a[i, :]


def _stack(rows: list[Any], xp: Any) -> Any:
    vertcat = getattr(xp, "vertcat", None)
    return vertcat(*rows) if vertcat is not None else np.stack(rows, axis=0)


def joint_torque_limits_Nm(
    angles_rad: Any,
    velocities_rad_s: Any,
    body_mass_kg: float,
    sex: Sex = "male",
    age_group: AgeGroup = "young",
    xp: Any = np,
    height_m: float | None = None,
) -> tuple[Any, Any]:
    """(lower, upper) bounds on the model's u for the six joints, N m: both legs summed at the ankle, knee and hip.

    angles_rad, velocities_rad_s: the anatomical angles and their rates, shape (6,) or (6, N) (numpy), or 6 x N
    SX/MX with xp=casadi; the bounds have the same shape. In the sign of u (U_EXTENSOR_SIGN): the extensors bound u
    from above where extension is +u (knee) and from below where it is -u (ankle plantarflexion, hip, trunk, neck);
    lower < 0 < upper always.
    """
    if isinstance(angles_rad, np.ndarray | list | tuple):
        angles_rad = np.asarray(angles_rad, dtype=float)
        velocities_rad_s = np.asarray(velocities_rad_s, dtype=float)
    lower, upper = [], []
    for i, joint in enumerate(JOINTS):
        theta, rate = _row(angles_rad, i), _row(velocities_rad_s, i)
        ext, flex = (
            LEGS[joint]
            * max_torque_per_leg_Nm(joint, d, theta, rate, body_mass_kg, sex, age_group, xp, height_m)
            for d in DIRECTIONS
        )
        if U_EXTENSOR_SIGN[i] > 0:
            lower.append(-flex)
            upper.append(ext)
        else:
            lower.append(-ext)
            upper.append(flex)
    return _stack(lower, xp), _stack(upper, xp)


def isometric_bounds_Nm(
    body_mass_kg: float, sex: Sex = "male", age_group: AgeGroup = "young", height_m: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) on u at each direction's best angle and no motion, both legs summed: the constant bounds
    (TORQUE_LOWER_NM / TORQUE_UPPER_NM's shape) a person has at most."""
    lower, upper = np.zeros(len(JOINTS)), np.zeros(len(JOINTS))
    for i, joint in enumerate(JOINTS):
        ext, flex = (
            LEGS[joint] * body_mass_kg * isometric_peak_Nm_per_kg(joint, d, sex, age_group, height_m)
            for d in DIRECTIONS
        )
        lower[i], upper[i] = (-flex, ext) if U_EXTENSOR_SIGN[i] > 0 else (-ext, flex)
    return lower, upper


def peak_table_Nm_per_kg(
    sex: Sex = "male",
    age_group: AgeGroup = "young",
    velocities_deg_s: tuple[float, ...] = (0.0, 180.0),
    height_m: float | None = None,
) -> dict[tuple[str, Direction], tuple[float, ...]]:
    """(joint, direction) -> the torque per leg per kg at the best angle, concentric at each velocity (deg/s), for
    reports. Includes the floor and the smoothing (within 0.01 % of the bare form above the floor)."""
    out: dict[tuple[str, Direction], tuple[float, ...]] = {}
    for joint in JOINTS:
        for direction in DIRECTIONS:
            c = coefficients(joint, direction, sex, age_group)
            rate = [-v * DEG if direction == "extensor" else v * DEG for v in velocities_deg_s]
            out[(joint, direction)] = tuple(
                float(max_torque_per_leg_Nm(joint, direction, c.c3, r, 1.0, sex, age_group, np, height_m))
                for r in rate
            )
    return out


__all__ = [
    "AGE_GROUPS",
    "DIRECTIONS",
    "FLOOR_SHARE",
    "JOINTS",
    "LEGS",
    "REFERENCE_HEIGHT_M",
    "SEXES",
    "STRENGTH_NORMS",
    "StrengthNorm",
    "TorqueCoefficients",
    "U_EXTENSOR_SIGN",
    "age_group_for",
    "angle_factor",
    "available_share",
    "coefficients",
    "isometric_bounds_Nm",
    "isometric_peak_Nm_per_kg",
    "joint_torque_limits_Nm",
    "max_torque_per_leg_Nm",
    "peak_table_Nm_per_kg",
    "shortening_velocity",
    "velocity_factor",
]
