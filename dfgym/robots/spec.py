"""What dfgym needs to know of a robot, in one frozen dataclass per robot (``dfgym/robots/<name>.py``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from dfgym.gains import limit_key

CONTROL_MODES = ("torque", "acceleration")


@dataclass(frozen=True)
class RobotSpec:
    """A robot: its model, how the env drives it, and its controllers' defaults.

    ``urdf``: a file of ``assets/``, or an absolute path (one capsule collision shape per
    wire-model segment, see :class:`dfgym.models.RobotModel`); ``ee_frame``: the end-effector frame, where the wire
    model ends. ``control_mode``: ``"torque"`` (the action is a joint torque, eq 9; PyBullet's
    motors off) or ``"acceleration"`` (a joint-acceleration reference integrated into
    position and velocity references that PyBullet's joint loops track with
    ``position_gain`` and ``velocity_gain``, Fig. 4). The control period is
    ``physics_dt * substeps``. ``action_scale``: the physical command of a unit action, per
    joint (None: the URDF's effort limits). ``home``: a rest configuration inside the joint
    limits. ``controller``: the defaults of the policies' parameters (``gamma``, ``k_d``,
    ``k_p``, ``k_o``, ``zeta``, ``alpha``, ``beta``; the paper's where it gives them; may be
    empty: then they must be passed), and the stable ranges measured for it: ``min_eps`` and
    ``max_gains`` (largest gains, keys of ``MAX_GAIN_KEYS``; :func:`dfgym.policies.base.check_gain`). ``eps``: the default eps of eq 1-2 in this robot's envs.
    ``sensor_link``: the first link of the wrist force/torque sensor's side (it and every link
    after it), or None. ``human_cell``: the layout of the human cell for this robot
    (:class:`HumanCellLayout`, below), or None if it has no human-cell envs.
    Derived quantities (reach, bounds) come from the model (:class:`dfgym.models.RobotModel`);
    ``reach`` overrides the model's bound of the wire model's distance from the base (m) in the
    observation space's bounds, where an id's space must stay as it was.
    """

    name: str
    urdf: str
    ee_frame: str
    control_mode: str
    physics_dt: float
    substeps: int
    home: tuple[float, ...]
    eps: float
    action_scale: tuple[float, ...] | None = None
    controller: dict = field(default_factory=dict, hash=False)
    sensor_link: str | None = None
    position_gain: float = 0.5
    velocity_gain: float = 1.0
    human_cell: Any = None
    reach: float | None = None

    def __post_init__(self) -> None:
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"{self.name}: control_mode must be one of {CONTROL_MODES}, got {self.control_mode!r}")
        if not (self.physics_dt > 0.0 and isinstance(self.substeps, int) and self.substeps >= 1):
            raise ValueError(f"{self.name}: physics_dt must be > 0 and substeps an int >= 1")
        if not self.eps > 0.0:
            raise ValueError(f"{self.name}: eps must be > 0, got {self.eps!r}")
        if self.control_mode == "acceleration" and (self.action_scale is None or self.sensor_link is None):
            raise ValueError(f"{self.name}: an acceleration-controlled robot needs action_scale (rad/s^2 of a "
                             "unit action) and sensor_link (eq 20's wrist wrench)")
        object.__setattr__(self, "controller", dict(self.controller))
        _check_max_gains(self.name, self.controller)

    @property
    def control_dt(self) -> float:
        """The control period (s): one env step."""
        return self.physics_dt * self.substeps


MAX_GAIN_KEYS = ("alpha", "beta", "alpha_per_field", "beta_per_field", "repulsion_gain")
"""The gains a spec's ``controller["max_gains"]`` may bound (``*_per_field``: FieldGain factors)."""


def _check_max_gains(robot: str, controller: dict) -> None:
    """ValueError unless ``max_gains`` (if given) maps keys of MAX_GAIN_KEYS to positive numbers
    that the controller defaults stay within."""
    limits = controller.get("max_gains")
    if limits is None:
        return
    if not isinstance(limits, Mapping) or not set(limits) <= set(MAX_GAIN_KEYS):
        raise ValueError(f"{robot}: max_gains must be a dict with keys among {', '.join(MAX_GAIN_KEYS)}, got {limits!r}")
    for key, limit in limits.items():
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit > 0.0:
            raise ValueError(f"{robot}: max_gains[{key!r}] must be a positive number, got {limit!r}")
    for name in ("alpha", "beta", "repulsion_gain"):
        default = controller.get(name)
        key, size = limit_key(name, default)
        if isinstance(size, (int, float)) and key in limits and size > limits[key]:
            raise ValueError(f"{robot}: the default {name} ({default}) is above max_gains[{key!r}] = {limits[key]}")


@dataclass(frozen=True)
class ReachRegion:
    """Where random reach goals are drawn (:class:`dfgym.tasks.reach_pose.ReachPose`).

    The goal configuration is ``centre + (rng.uniform(q_lower, q_upper) - centre) * joint_fraction``
    (``centre`` None: zero, ``rng.uniform(q_lower, q_upper) * joint_fraction``) and is kept if
    the tool is ``height`` (m) above the table top and ``radius`` (m) from the base axis, with
    x > ``x_min``, every wire-model point but the first ``clearance`` above the table, and
    ``|q[wrist_joint]| > wrist_margin`` (away from the wrist singularity). The start is
    ``start`` plus a uniform offset of at most ``start_noise`` rad per joint.
    """

    start: tuple[float, ...]
    joint_fraction: tuple[float, ...]
    height: tuple[float, float]
    radius: tuple[float, float]
    x_min: float
    clearance: float
    wrist_joint: int
    wrist_margin: float
    start_noise: float = 0.2
    centre: tuple[float, ...] | None = None


@dataclass(frozen=True)
class HumanCellLayout:
    """The human cell as placed for one robot.

    ``table`` and ``pedestal``: boxes as ``dict(half_extents=..., position=...)`` (m);
    ``floor_z``: the floor's height (m); ``cycle_goals``: section 6's two goal positions (m),
    reached with the tool pointing along ``cycle_orientation`` (x, y, z, w) from
    ``cycle_start`` (a configuration at the second goal); the balloon (``balloon_radius``,
    contact ``balloon_stiffness`` N/m and ``balloon_damping`` N s/m) goes on the table under
    the first goal; ``reach``: the random reach goals' region; ``script_params``: per human
    script of :data:`dfgym.sim.human_scripts.SCRIPTS`, the cell's geometry as its parameters;
    ``scripts``: the default script per task name; ``camera``: keyword arguments of
    :meth:`dfgym.sim.world.World.render`.
    """

    table: Mapping = field(hash=False)
    pedestal: Mapping = field(hash=False)
    floor_z: float
    cycle_goals: tuple[tuple[float, float, float], tuple[float, float, float]]
    cycle_orientation: tuple[float, float, float, float]
    cycle_start: tuple[float, ...]
    reach: ReachRegion
    script_params: Mapping = field(default_factory=dict, hash=False)
    scripts: Mapping = field(default_factory=lambda: {"cycle": "varied_walk_in", "reach_pose": "random_walk"},
                             hash=False)
    balloon_radius: float = 0.13
    balloon_stiffness: float = 400.0
    balloon_damping: float = 20.0
    camera: Mapping = field(default_factory=dict, hash=False)

    @property
    def balloon_position(self) -> tuple[float, float, float]:
        """On the table under the first cycle goal."""
        x, y, _ = self.cycle_goals[0]
        return (x, y, self.balloon_radius)
