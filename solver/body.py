"""Segment parameters of the six-link body: the paper's Table 1 and a de Leva (1996) body scaled to a patient.

Links, bottom to top: 1 shank, 2 thigh, 3 pelvis, 4 lower torso, 5 upper torso, 6 head and neck. Joint i joins
link i-1 to link i: ankle, knee, hip, lumbar, thoracic, neck. Shank and thigh stand for both legs together.

| symbol | meaning                                             | unit      |
|--------|-----------------------------------------------------|-----------|
| m_i    | mass of link i                                      | kg        |
| L_i    | length of link i (lower joint to upper joint)       | m         |
| d_i    | COM distance from the link's lower joint            | m         |
| I_i    | moment of inertia about the COM (sagittal axis)     | kg m^2    |
| k_i    | stiffness of the passive spring at joint i          | N m/rad   |
| c_i    | damping of the passive damper at joint i            | N m s/rad |
| m_feet | mass of both feet (on the floor, not a link)        | kg        |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.scenario import PAPER_SUBJECT_HEIGHT_M, Scenario

LINKS = ("shank", "thigh", "pelvis", "lower_torso", "upper_torso", "head_neck")
JOINTS = ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")
N_LINKS = 6
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class Body:
    name: str
    mass_kg: np.ndarray  # m_i
    length_m: np.ndarray  # L_i
    com_m: np.ndarray  # d_i, from the lower joint
    inertia_kgm2: np.ndarray  # I_i about the COM
    stiffness_Nm_rad: np.ndarray  # k_i at joint i
    damping_Nms_rad: np.ndarray  # c_i at joint i
    feet_mass_kg: float = 0.0

    @property
    def total_mass_kg(self) -> float:
        return float(self.mass_kg.sum() + self.feet_mass_kg)

    @property
    def weight_N(self) -> float:
        return self.total_mass_kg * GRAVITY_M_S2

    def as_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "links": list(LINKS),
            "mass_kg": self.mass_kg.tolist(),
            "length_m": self.length_m.tolist(),
            "com_from_lower_joint_m": self.com_m.tolist(),
            "inertia_kgm2": self.inertia_kgm2.tolist(),
            "joint_stiffness_Nm_rad": self.stiffness_Nm_rad.tolist(),
            "joint_damping_Nms_rad": self.damping_Nms_rad.tolist(),
            "feet_mass_kg": self.feet_mass_kg,
            "total_mass_kg": self.total_mass_kg,
        }


# Trunk springs and dampers, Table 1: each row's value belongs to the joint below the link it names
# (model.md).
_TRUNK_K = np.array([0.0, 0.0, 0.0, 1500.0, 2000.0, 1000.0])
_TRUNK_C = np.array([0.0, 0.0, 0.0, 30.0, 10.0, 50.0])


def paper_body() -> Body:
    """Table 1 of the paper, as written (source: its ref. [35], a 68.6 kg seated FE model).

    Kept with its oddities: the upper-torso COM (0.33 m) lies beyond its length (0.2749 m) and the shank COM
    sits at 96 % of its length from the ankle.
    """
    return Body(
        name="paper_table1",
        mass_kg=np.array([7.01, 25.95, 2.57, 4.25, 21.89, 5.41]),
        length_m=np.array([0.4384, 0.4198, 0.1718, 0.1281, 0.2749, 0.2705]),
        com_m=np.array([0.42, 0.309, 0.02, 0.03, 0.33, 0.078]),
        inertia_kgm2=np.array([0.113, 0.403, 0.01, 0.022, 0.546, 0.036]),
        stiffness_Nm_rad=_TRUNK_K.copy(),
        damping_Nms_rad=_TRUNK_C.copy(),
    )


# de Leva (1996), Table 4, male; reference subject 1.741 m, 73 kg (model.md).
# (mass fraction, COM fraction from the TOP endpoint, radius of gyration / length, reference length m)
_DE_LEVA = {
    "shank": (0.0433, 0.4395, 0.246, 0.4403),
    "thigh": (0.1416, 0.4095, 0.329, 0.4222),
    "pelvis": (0.1117, 0.6115, 0.551, 0.1457),
    "lower_torso": (0.1633, 0.4502, 0.383, 0.2155),
    "upper_torso": (0.1596, 0.2999, 0.454, 0.1707),
    "head_neck": (0.0694, 0.5002, 0.315, 0.2429),
}
_DE_LEVA_HEIGHT_M = 1.741
_ARMS_MASS_FRACTION = 2 * (0.0271 + 0.0162 + 0.0061)  # upper arm + forearm + hand, both sides
_FEET_MASS_FRACTION = 2 * 0.0137  # de Leva foot, both sides
# Arms crossed over the chest (the usual clinical STS protocol): their mass sits on the upper torso at mid-
# length.
_ARMS_POSITION_ON_UPPER_TORSO = 0.5


def de_leva_body(mass_kg: float, height_m: float) -> Body:
    scale = height_m / _DE_LEVA_HEIGHT_M
    m, length, d, inertia = [], [], [], []
    for link in LINKS:
        frac_m, frac_com_top, r_gyr, ref_len = _DE_LEVA[link]
        legs = 2.0 if link in ("shank", "thigh") else 1.0
        mi = legs * frac_m * mass_kg
        li = ref_len * scale
        m.append(mi)
        length.append(li)
        d.append((1.0 - frac_com_top) * li)  # the model measures from the lower joint
        inertia.append(mi * (r_gyr * li) ** 2)
    # Lump the arms into the upper torso (link 5): new COM and parallel-axis inertia.
    u = LINKS.index("upper_torso")
    m_arms = _ARMS_MASS_FRACTION * mass_kg
    d_arms = _ARMS_POSITION_ON_UPPER_TORSO * length[u]
    m_tot = m[u] + m_arms
    d_tot = (m[u] * d[u] + m_arms * d_arms) / m_tot
    inertia[u] = inertia[u] + m[u] * (d[u] - d_tot) ** 2 + m_arms * (d_arms - d_tot) ** 2
    m[u], d[u] = m_tot, d_tot
    return Body(
        name="de_leva_1996",
        mass_kg=np.array(m),
        length_m=np.array(length),
        com_m=np.array(d),
        inertia_kgm2=np.array(inertia),
        stiffness_Nm_rad=_TRUNK_K.copy(),
        damping_Nms_rad=_TRUNK_C.copy(),
        feet_mass_kg=_FEET_MASS_FRACTION * mass_kg,
    )


def body_for(scenario: Scenario) -> Body:
    if scenario.body_mass_kg is None or scenario.body_height_m is None:
        return paper_body()
    return de_leva_body(scenario.body_mass_kg, scenario.body_height_m)


# --- The foot (model 2.0): where the floor may push, scaled with height.
# Winter (2009, Biomechanics and Motor Control of Human Movement, Fig. 4.1): foot length 0.152 H, ankle height
# 0.039 H (de Leva's heel-to-toe-tip foot, 0.2581 m at 1.741 m, is 0.148 H: the same within 3 %).
FOOT_LENGTH_PER_HEIGHT = 0.152
ANKLE_HEIGHT_PER_HEIGHT = 0.039
# The ankle centre lies a fifth of the foot's length ahead of the heel (our choice: neither table gives it; it
# puts the heel 5.3 cm behind the ankle at 1.75 m, as the prototype's -0.05 / +0.20 m foot in model.md).
ANKLE_FROM_HEEL_SHARE = 0.2
# de Leva (1996): the foot's COM lies 44.15 % of its length from the heel, at about half the ankle height.
FOOT_COM_FROM_HEEL_SHARE = 0.4415
# Coefficients of static friction (model.md's prototype): shoe on a dry floor 0.8 (measured shoe-floor
# coefficients on dry floors lie about 0.5-1.0), clothed buttocks on a seat 0.5.
FLOOR_FRICTION = 0.8
SEAT_FRICTION = 0.5


@dataclass(frozen=True)
class Foot:
    """Both feet, as one base of support; x forward of the ankle, y up from the ankle (the floor is at -ankle)."""

    length_m: float
    ankle_height_m: float
    heel_x_m: float
    toe_x_m: float
    com_x_m: float
    com_y_m: float

    def as_dict(self) -> dict[str, float]:
        return {
            "length_m": self.length_m,
            "ankle_height_m": self.ankle_height_m,
            "heel_x_m": self.heel_x_m,
            "toe_x_m": self.toe_x_m,
        }


def foot_for_height(height_m: float) -> Foot:
    length = FOOT_LENGTH_PER_HEIGHT * height_m
    ankle = ANKLE_HEIGHT_PER_HEIGHT * height_m
    heel = -ANKLE_FROM_HEEL_SHARE * length
    return Foot(
        length_m=length,
        ankle_height_m=ankle,
        heel_x_m=heel,
        toe_x_m=heel + length,
        com_x_m=heel + FOOT_COM_FROM_HEEL_SHARE * length,
        com_y_m=-0.5 * ankle,
    )


def body_height_m(scenario: Scenario) -> float:
    """The person's height: the scenario's, or the paper subject's for the Table 1 body."""
    return scenario.body_height_m or PAPER_SUBJECT_HEIGHT_M


def foot_for(scenario: Scenario) -> Foot:
    return foot_for_height(body_height_m(scenario))
