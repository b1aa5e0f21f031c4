"""ISO/TS 15066 numbers and formulas: power and force limiting, speed and separation monitoring.

The body-region table is ISO/TS 15066 Annex A (quasi-static limits) as given in
``REFERENCE.md``; it is written here once, as data. Transient contact allows
:data:`TRANSIENT_FACTOR` times the quasi-static force, except on the head and face, where
transient contact is not permitted (their maximum relative speed is 0).

Power and force limiting (Annex A.3): ``v_rel,max = F / sqrt(mu k)`` with the reduced mass
``mu = (1/m_H + 1/m_R)^-1`` and the robot's effective mass ``m_R = M/2 + m_L``.

Speed and separation monitoring (clause 5.5.4): ``S_p = S_h + S_r + S_s + C + Z_d + Z_r`` with
``S_h = v_h (T_r + T_s)``, ``S_r = v_r T_r``, ``S_s = v_r^2 / (2 a)`` and ``T_s = v_r / a``
(constant stopping deceleration ``a``), which is the form whose solution for ``S_p = d`` is
REFERENCE.md's ``v_r,max``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dfgym._checks import non_negative, positive


@dataclass(frozen=True)
class RegionLimits:
    """Quasi-static limits of one body region (SI units)."""

    f_max: float  # maximum force (N)
    p_max: float  # maximum pressure (N/m^2)
    k: float  # effective spring constant (N/m)
    m_h: float  # effective mass of the body region (kg)


def _region(f_max: float, p_max_n_cm2: float, k_n_mm: float, m_h: float) -> RegionLimits:
    return RegionLimits(f_max, p_max_n_cm2 * 1e4, k_n_mm * 1e3, m_h)


REGIONS: dict[str, RegionLimits] = {
    # region: F_max (N), p_max (N/cm^2), k (N/mm), m_H (kg)  -- REFERENCE.md, ISO/TS 15066 Annex A
    "skull/forehead": _region(130, 130, 150, 4.4),
    "face": _region(65, 110, 75, 4.4),
    "neck": _region(150, 140, 50, 1.2),
    "back/shoulders": _region(210, 160, 35, 40),
    "chest": _region(140, 120, 25, 40),
    "abdomen": _region(110, 140, 10, 40),
    "pelvis": _region(180, 210, 25, 40),
    "upper arm/elbow": _region(150, 190, 30, 3),
    "lower arm/wrist": _region(160, 180, 40, 2),
    "hands/fingers": _region(140, 200, 75, 0.6),
    "thighs/knees": _region(220, 250, 50, 75),
    "lower legs": _region(130, 220, 60, 75),
}
"""ISO/TS 15066 Annex A body regions and their quasi-static limits."""

TRANSIENT_FACTOR = 2.0
"""Transient-contact limits are this multiple of the quasi-static ones."""
TRANSIENT_NOT_PERMITTED = frozenset({"skull/forehead", "face"})
"""Regions where transient contact is not permitted (head contact)."""

HUMAN_SPEED = 1.6
"""Human approach speed v_h (m/s) when not tracked (ISO 13855 walking speed)."""


def contact_damping(region: str) -> float:
    """Damping (N s/m) dfgym gives a contact with ``region``: 2 sqrt(k m_H), a critically damped
    spring of the region's effective spring constant k and effective mass m_H (the standard gives
    k and m_H, no damping)."""
    limits = REGIONS[region]
    return 2.0 * math.sqrt(limits.k * limits.m_h)


def robot_effective_mass(moving_mass: float, payload: float = 0.0) -> float:
    """m_R = M/2 + m_L (kg): M the robot's moving mass, m_L the payload."""
    return positive("moving_mass", moving_mass) / 2.0 + non_negative("payload", payload)


def reduced_mass(m_h: float, m_r: float) -> float:
    """mu = (1/m_H + 1/m_R)^-1 (kg)."""
    return 1.0 / (1.0 / positive("m_h", m_h) + 1.0 / positive("m_r", m_r))


def max_relative_speed(region: str, m_r: float, transient: bool = True) -> float:
    """v_rel,max = F / sqrt(mu k) (m/s) for ``region`` against a robot of effective mass m_r.

    ``transient=True`` uses F = TRANSIENT_FACTOR * F_max and returns 0 for the regions in
    TRANSIENT_NOT_PERMITTED; ``transient=False`` uses the quasi-static F_max.
    """
    if region not in REGIONS:
        raise ValueError(f"region must be one of {sorted(REGIONS)}, got {region!r}")
    limits = REGIONS[region]
    if transient and region in TRANSIENT_NOT_PERMITTED:
        return 0.0
    force = transient_force_limit(region) if transient else limits.f_max
    return force / math.sqrt(reduced_mass(limits.m_h, m_r) * limits.k)


def transient_force_limit(region: str) -> float:
    """The transient contact force limit (N) of ``region``: TRANSIENT_FACTOR * F_max."""
    return REGIONS[region].f_max * TRANSIENT_FACTOR


@dataclass(frozen=True)
class SeparationParams:
    """Constants of the protective separation distance S_p (SI units).

    t_r: reaction time of the system (s); a: robot stopping deceleration (m/s^2), which
    gives the stopping time T_s = v_r / a and distance S_s = v_r^2 / (2 a); c: intrusion
    distance (m); z_d: human position uncertainty (m); z_r: robot position uncertainty (m);
    v_h: human speed (m/s). Defaults: 0.1 s, 5 m/s^2, 0.1 m, 0.05 m (a skeleton tracker such
    as the paper's Kinect), 0.01 m, and the untracked walking speed 1.6 m/s.
    """

    t_r: float = 0.1
    a: float = 5.0
    c: float = 0.1
    z_d: float = 0.05
    z_r: float = 0.01
    v_h: float = HUMAN_SPEED

    def __post_init__(self) -> None:
        non_negative("t_r", self.t_r)
        positive("a", self.a)
        for name in ("c", "z_d", "z_r", "v_h"):
            non_negative(name, getattr(self, name))


def protective_separation(v_r: np.ndarray | float, params: SeparationParams = SeparationParams()) -> np.ndarray:
    """S_p (m) for robot speeds v_r (m/s, >= 0), elementwise."""
    v_r = np.asarray(v_r, dtype=np.float64)
    if not (np.isfinite(v_r).all() and (v_r >= 0.0).all()):
        raise ValueError("v_r must be finite and >= 0")
    t_s = v_r / params.a
    s_h = params.v_h * (params.t_r + t_s)
    s_r = v_r * params.t_r
    s_s = v_r * v_r / (2.0 * params.a)
    return s_h + s_r + s_s + params.c + params.z_d + params.z_r


def max_robot_speed(d: float, params: SeparationParams = SeparationParams()) -> float:
    """Largest robot speed (m/s) with S_p <= d: REFERENCE.md's v_r,max, 0 if d is too small.

    C + Z_d + Z_r is subtracted from d as one allowance (C in REFERENCE.md's formula).
    """
    a, t_r, v_h = params.a, params.t_r, params.v_h
    free = float(d) - params.c - params.z_d - params.z_r
    radicand = v_h**2 + (a * t_r) ** 2 + 2.0 * a * free
    if radicand <= 0.0:
        return 0.0
    return max(0.0, math.sqrt(radicand) - (v_h + a * t_r))
