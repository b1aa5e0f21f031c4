"""Scripted human motions: pose and pose rate as pure functions of time.

A script is called as ``pose, pose_dot = script(t)`` (both (14,), POSE_NAMES layout); the
rate is the exact analytic time derivative. Scripts hold no state that is stepped forward:
the same parameters (and the same seed) give the same motion bit for bit at any t, and a
reset is simply t = 0. Build them with :func:`make_script`. Parameters are checked and packed
into a float64 array at construction; each call runs one compiled kernel of that array and t.

In an env the cell gives every script its geometry (where to stand, the cell's extent: the
``script_params`` of :class:`dfgym.cells.human.HumanCellLayout`); the constructors' own
defaults, for standalone use, are the IRB-140 cell's (:mod:`dfgym.robots.irb140`). A new
script is a Script subclass with a compiled kernel, registered with :func:`register_script`
(docs/extending.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Integral, Real

import numpy as np

from dfgym._jit import njit
from dfgym.sim.skeleton import KEYPOINT_INDEX, POSE_INDEX, POSE_SIZE, Skeleton, standing_pose

CELL_RADIUS = 2.0  # m: the workcell, a disc around the robot base
WORK_POSITION = (1.2, -0.1)  # m: where the human stands to work beside the table
FLOOR_Z = -0.75  # m
MAX_SPEED = 1.6  # m/s, ISO 13855 walking approach speed

# Gait: amplitudes (rad) at the nominal speed, stride (m per gait cycle, two steps).
_HIP_SWING, _KNEE_FLEX, _ARM_SWING, _WALK_ELBOW = 0.35, 0.6, 0.3, 0.3
_STRIDE = 1.4
_NOMINAL_SPEED = 1.3

_I = POSE_INDEX
_ARM = {"left": _I["left_shoulder_azimuth"], "right": _I["right_shoulder_azimuth"]}

# Working over the table: trunk pitch, and per arm (azimuth, elevation, elbow) as
# centre, amplitude (rad), angular frequency (rad/s), phase (rad, left arm; right + pi/2).
_WORK_PITCH = 0.2
_WORK_ARM = np.array(((-0.3, 0.15, 1.9, 0.0), (0.35, 0.12, 3.1, 1.0), (1.05, 0.15, 2.5, 2.0)))
_WORK_BLEND = 1.0  # s to raise the arms to the work posture, and to lower them
_RAMP = 0.5  # s of speed ramp at each end of a walk

# pose indices as plain ints for the kernels
_PITCH, _LEFT_ARM, _RIGHT_ARM = _I["torso_pitch"], _ARM["left"], _ARM["right"]
_GAIT_JOINTS = tuple(_I[name] for name in (
    "left_hip", "right_hip", "left_knee", "right_knee", "left_shoulder_elevation",
    "right_shoulder_elevation", "left_elbow", "right_elbow"))


# Kernels: compiled, called with t (float) and the script's float64 parameter array.

@njit
def _travel(leg, tau):
    """Distance, speed and acceleration ``tau`` s after setting off along ``leg`` (_Leg.params)."""
    length, v, r, T = leg[4], leg[5], leg[6], leg[7]
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= T:
        return length, 0.0, 0.0
    if tau < r:
        w = math.pi * tau / r
        return (0.5 * v * (tau - r / math.pi * math.sin(w)), 0.5 * v * (1.0 - math.cos(w)),
                0.5 * v * math.pi / r * math.sin(w))
    if tau <= T - r:
        return v * (tau - 0.5 * r), v, 0.0
    sigma = T - tau
    w = math.pi * sigma / r
    return (length - 0.5 * v * (sigma - r / math.pi * math.sin(w)),
            0.5 * v * (1.0 - math.cos(w)), -0.5 * v * math.pi / r * math.sin(w))


@njit
def _smoothstep(t, t0, t1):
    """Minimum-jerk 0 -> 1 over [t0, t1] and its derivative."""
    if t <= t0:
        return 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0
    d = t1 - t0
    u = (t - t0) / d
    w = 1.0 - u  # squared as w * w: CPython's w ** 2 (libm pow) is 1 ulp off for ~0.1 % of w
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)), 30.0 * u * u * (w * w) / d


@njit
def _add_gait(q, qd, phase, phase_rate, m, m_rate):
    """Add leg and arm swing at gait ``phase``, scaled by ``m`` (1 at the nominal speed)."""
    s, c = math.sin(phase), math.cos(phase)
    # angle / m and d(angle / m) / d(phase) of each of _GAIT_JOINTS
    f = (_HIP_SWING * s, -_HIP_SWING * s, 0.5 * _KNEE_FLEX * (1.0 + c),
         0.5 * _KNEE_FLEX * (1.0 - c), -_ARM_SWING * s, _ARM_SWING * s, _WALK_ELBOW, _WALK_ELBOW)
    df = (_HIP_SWING * c, -_HIP_SWING * c, -0.5 * _KNEE_FLEX * s, 0.5 * _KNEE_FLEX * s,
          -_ARM_SWING * c, _ARM_SWING * c, 0.0, 0.0)
    for k in range(len(_GAIT_JOINTS)):
        i = _GAIT_JOINTS[k]
        q[i] += m * f[k]
        qd[i] += m_rate * f[k] + m * df[k] * phase_rate


@njit
def _add_work(q, qd, tau, b, db):
    """Add the work posture and arm motion ``tau`` s into the work, blended in by ``b``."""
    q[_PITCH] += b * _WORK_PITCH
    qd[_PITCH] += db * _WORK_PITCH
    for arm in range(2):
        first, shift = (_LEFT_ARM, 0.0) if arm == 0 else (_RIGHT_ARM, 0.5 * math.pi)
        for j in range(3):
            centre, amp, w, ph = _WORK_ARM[j, 0], _WORK_ARM[j, 1], _WORK_ARM[j, 2], _WORK_ARM[j, 3]
            angle = centre + amp * math.sin(w * tau + ph + shift)
            rate = amp * w * math.cos(w * tau + ph + shift)
            q[first + j] += b * angle
            qd[first + j] += db * angle + b * rate


@njit
def _static(t, p, out):
    """Static: p is the pose."""
    out[0, :] = p
    out[1, :] = 0.0


@njit
def _walk_in_and_leave(t, p, out):
    """WalkInAndLeave: p = walk-in, arrival and walk-out times, initial heading, the two turns,
    the speed, then the _Leg.params of the way in and of the way out."""
    q, qd = out[0], out[1]
    q[:] = 0.0
    qd[:] = 0.0
    arrival, walk_out, speed = p[1], p[2], p[6]
    leg, t0 = (p[7:15], p[0]) if t < walk_out else (p[15:23], walk_out)
    s, v, a = _travel(leg, t - t0)
    q[0], q[1] = leg[0] + s * leg[2], leg[1] + s * leg[3]
    qd[0], qd[1] = v * leg[2], v * leg[3]
    half_turn = 0.5 * _WORK_BLEND
    u1, du1 = _smoothstep(t, arrival - half_turn, arrival + half_turn)
    u2, du2 = _smoothstep(t, walk_out - half_turn, walk_out + half_turn)
    q[2] = p[3] + p[4] * u1 + p[5] * u2
    qd[2] = p[4] * du1 + p[5] * du2
    _add_gait(q, qd, 2.0 * math.pi * s / _STRIDE, 2.0 * math.pi * v / _STRIDE, v / speed,
              a / speed)
    b1, db1 = _smoothstep(t, arrival, arrival + _WORK_BLEND)
    b2, db2 = _smoothstep(t, walk_out - _WORK_BLEND, walk_out)
    b, db = b1 - b2, db1 - db2
    if b > 0.0:
        _add_work(q, qd, t - arrival, b, db)


@njit
def _reach_into_workspace(t, p, out):
    """ReachIntoWorkspace: p = the four blend times, the rest pose, full reach minus rest."""
    n = out.shape[1]
    u1, du1 = _smoothstep(t, p[0], p[1])
    u2, du2 = _smoothstep(t, p[2], p[3])
    u, du = u1 - u2, du1 - du2
    for i in range(n):
        out[0, i] = p[4 + i] + u * p[4 + n + i]
        out[1, i] = du * p[4 + n + i]


@njit
def _random_walk(t, p, out):
    """RandomWalk: p = centre x, y, base heading, then (amplitude, omega, phase) per term."""
    q, qd = out[0], out[1]
    q[:] = 0.0
    qd[:] = 0.0
    n = (p.shape[0] - 3) // 6
    acc = (0.0, 0.0)
    for i in range(2):
        x, v, a = p[i], 0.0, 0.0
        for k in range(3 + 3 * n * i, 3 + 3 * n * (i + 1), 3):
            amp, w, ph = p[k], p[k + 1], p[k + 2]
            s, c = math.sin(w * t + ph), math.cos(w * t + ph)
            x += amp * s
            v += amp * w * c
            a -= amp * w * w * s
        q[i], qd[i] = x, v
        acc = (a, acc[1]) if i == 0 else (acc[0], a)
    x, y, vx, vy = q[0], q[1], qd[0], qd[1]
    cx, cy = p[0], p[1]
    # facing the base; the angle of (x, y) relative to the rectangle's centre never wraps
    q[2] = p[2] + math.atan2(cx * y - cy * x, cx * x + cy * y)
    qd[2] = (x * vy - y * vx) / (x * x + y * y)
    n2 = _NOMINAL_SPEED * _NOMINAL_SPEED
    rate = 2.0 * math.pi * _NOMINAL_SPEED / _STRIDE
    _add_gait(q, qd, rate * t, rate, (vx * vx + vy * vy) / n2,
              2.0 * (vx * acc[0] + vy * acc[1]) / n2)



class Script:
    """Base of the scripts: ``script(t) -> (pose, pose_dot)``.

    A subclass sets ``_params`` (a float64 array) and ``_kernel``, a compiled
    ``kernel(t, params, out)`` that writes the pose into out[0] and its rate into out[1].
    """

    random = False  # whether make_script passes it the rng
    _params: np.ndarray
    _kernel: staticmethod

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t!r}")
        out = np.empty((2, POSE_SIZE))
        self._kernel(float(t), self._params, out)
        return out[0], out[1]


class Static(Script):
    """Standing still, arms hanging, at ``position`` facing ``heading`` (default: the robot)."""

    def __init__(self, position: Sequence[float] = WORK_POSITION, heading: float = math.pi) -> None:
        x, y = _point(position, "position", 2)
        _finite(heading, "heading")
        self._params = standing_pose(x, y, heading)

    _kernel = staticmethod(_static)


class WalkInAndLeave(Script):
    """Walks into the cell, works at the table, walks out (section 6's operator).

    The human stands at ``start`` (outside the cell disc of radius ``cell_radius`` around the
    robot base), walks in a straight line to ``work_position`` at ``speed`` (raised-cosine
    speed ramps of ``ramp`` s at both ends) so that the torso crosses the cell boundary at
    ``enter_time``; turns to ``work_heading`` and works with both arms over the table; then
    walks to ``exit`` (default: back to ``start``), crossing the boundary at ``leave_time``.
    With the defaults: walks 5.3-8.4 s, enters at 7.0 s, works 8.4-31.6 s (arms up by
    9.4 s, down by 31.6 s), walks out 31.6-34.7 s, leaves the cell at 33.0 s.
    """

    def __init__(self, start: Sequence[float] = (1.2, -3.5),
                 work_position: Sequence[float] = WORK_POSITION, work_heading: float = math.pi,
                 exit: Sequence[float] | None = None, enter_time: float = 7.0,
                 leave_time: float = 33.0, speed: float = _NOMINAL_SPEED, ramp: float = _RAMP,
                 cell_radius: float = CELL_RADIUS) -> None:
        self._start = _point(start, "start", 2)
        self._work = _point(work_position, "work_position", 2)
        self._exit = self._start if exit is None else _point(exit, "exit", 2)
        _finite(work_heading, "work_heading")
        _finite(enter_time, "enter_time")
        _finite(leave_time, "leave_time")
        _in_range(speed, "speed", 0.0, MAX_SPEED, "m/s")
        _in_range(ramp, "ramp", 0.0, 5.0, "s")
        _in_range(cell_radius, "cell_radius", 0.0, 100.0, "m")
        if math.hypot(*self._start) <= cell_radius:
            raise ValueError(f"start must be outside the cell (|start| > {cell_radius}), "
                             f"got {start!r}")
        if math.hypot(*self._exit) <= cell_radius:
            raise ValueError(f"exit must be outside the cell (|exit| > {cell_radius}), "
                             f"got {exit!r}")
        if math.hypot(*self._work) >= cell_radius:
            raise ValueError(f"work_position must be inside the cell (|work_position| < "
                             f"{cell_radius}), got {work_position!r}")
        self._in = _Leg(self._start, self._work, speed, ramp, "start")
        self._out = _Leg(self._work, self._exit, speed, ramp, "exit")
        self.walk_in_time = enter_time - self._in.time_to(_cross(self._in, cell_radius))
        self.arrival_time = self.walk_in_time + self._in.duration
        self.walk_out_time = leave_time - self._out.time_to(_cross(self._out, cell_radius))
        if self.walk_out_time - self.arrival_time < 2.0 * _WORK_BLEND:
            raise ValueError(f"leave_time must be at least {2.0 * _WORK_BLEND} s of work after the "
                             f"arrival at {self.arrival_time:.2f} s, got {leave_time!r}")
        heading_in = math.atan2(self._in.uy, self._in.ux)
        turn_in = _wrap(work_heading - heading_in)
        turn_out = _wrap(math.atan2(self._out.uy, self._out.ux) - work_heading)
        self._params = np.array([
            self.walk_in_time, self.arrival_time, self.walk_out_time, heading_in, turn_in,
            turn_out, speed, *self._in.params, *self._out.params])

    _kernel = staticmethod(_walk_in_and_leave)


class VariedWalkIn(WalkInAndLeave):
    """Section 6's operator with what a real one varies drawn per episode from ``rng``.

    Uniform in the ranges, in this order: the bearings (from the robot base) of ``start`` and
    of ``exit`` on the circle of radius ``start_radius``, the work position in
    ``work_x_range`` x ``work_y_range``, the work heading, the time the torso enters the cell,
    the time worked there (``leave_time`` = ``enter_time`` + it) and the walking speed. The
    defaults are the IRB-140 cell's, around :class:`WalkInAndLeave`'s fixed experiment
    (bearing -1.24 rad, radius 3.7 m, work at (1.2, -0.1) facing pi, enters at 7 s, works
    26 s, 1.3 m/s): bearings +-0.28 rad, work position +-0.1 m in x and +-0.2 m in y, heading
    +-0.35 rad, enters at 5-10 s, works 20-28 s, walks at 1.0-1.6 m/s. ``start_radius`` must
    exceed ``cell_radius``, speeds lie in (0, 1.6] m/s, and the shortest work duration must cover
    the walks in and out at the slowest speed (2 (cell_radius / speed + 0.5 s) + 2 s), so that
    every draw is a valid walk.
    """

    random = True

    def __init__(self, rng: np.random.Generator, start_bearing_range: Sequence[float] = (-1.52, -0.96),
                 start_radius: float = 3.7, work_x_range: Sequence[float] = (1.1, 1.3),
                 work_y_range: Sequence[float] = (-0.3, 0.1),
                 work_heading_range: Sequence[float] = (math.pi - 0.35, math.pi + 0.35),
                 enter_time_range: Sequence[float] = (5.0, 10.0), work_duration_range: Sequence[float] = (20.0, 28.0),
                 speed_range: Sequence[float] = (1.0, 1.6), cell_radius: float = CELL_RADIUS) -> None:
        _generator(rng)
        ranges = {name: _interval(value, name, allow_equal=True) for name, value in (
            ("start_bearing_range", start_bearing_range), ("work_x_range", work_x_range),
            ("work_y_range", work_y_range), ("work_heading_range", work_heading_range),
            ("enter_time_range", enter_time_range), ("work_duration_range", work_duration_range),
            ("speed_range", speed_range))}
        _in_range(start_radius, "start_radius", cell_radius, 100.0, "m")
        for end in ranges["speed_range"]:
            _in_range(end, "speed_range", 0.0, MAX_SPEED, "m/s")
        # every draw must leave WalkInAndLeave its 2 blends of work: walking between the cell's
        # boundary and the work spot takes at most cell_radius / speed + the ramp, each way
        least = 2.0 * (cell_radius / ranges["speed_range"][0] + _RAMP) + 2.0 * _WORK_BLEND
        if ranges["work_duration_range"][0] < least:
            raise ValueError(f"work_duration_range must start at {least:.2f} s or later (the walk in and out at "
                             f"the slowest speed, and 2 s of work), got {work_duration_range!r}")
        bearings = rng.uniform(*ranges["start_bearing_range"], size=2)
        start, exit = ((start_radius * math.cos(b), start_radius * math.sin(b)) for b in bearings)
        work = (rng.uniform(*ranges["work_x_range"]), rng.uniform(*ranges["work_y_range"]))
        heading = rng.uniform(*ranges["work_heading_range"])
        enter = rng.uniform(*ranges["enter_time_range"])
        duration = rng.uniform(*ranges["work_duration_range"])
        speed = rng.uniform(*ranges["speed_range"])
        super().__init__(start=start, work_position=work, work_heading=heading, exit=exit, enter_time=enter,
                         leave_time=enter + duration, speed=speed, cell_radius=cell_radius)


class ReachIntoWorkspace(Script):
    """Stands at ``position`` and reaches with one arm toward ``target`` and back.

    The arm starts moving at ``start_time``, reaches full extension after ``reach_time`` s
    (the trunk leaning ``torso_pitch`` forward), holds ``hold_time`` s and is back after
    ``return_time`` s: joint-space minimum-jerk blends. At full reach the hand centre is on
    ``target`` if it is within reach, otherwise on the line from the shoulder to it at
    99.9 % of the arm length (``hand_position`` says where). ``heading`` defaults to facing
    the target. ``height`` and ``floor_z`` must be those of the Human the script drives.
    """

    def __init__(self, position: Sequence[float] = (1.05, -0.1),
                 target: Sequence[float] = (0.5, -0.1, 0.2), arm: str = "right",
                 heading: float | None = None, start_time: float = 2.0, reach_time: float = 1.0,
                 hold_time: float = 1.0, return_time: float = 1.0, torso_pitch: float = 0.3,
                 height: float = 1.75, floor_z: float = FLOOR_Z) -> None:
        x, y = _point(position, "position", 2)
        goal = _point(target, "target", 3)
        if arm not in _ARM:
            raise ValueError(f"arm must be 'left' or 'right', got {arm!r}")
        if heading is None:
            heading = math.atan2(goal[1] - y, goal[0] - x)
        _finite(heading, "heading")
        _finite(start_time, "start_time")
        _in_range(reach_time, "reach_time", 0.0, math.inf, "s")
        _in_range(return_time, "return_time", 0.0, math.inf, "s")
        _in_range(hold_time, "hold_time", 0.0, math.inf, "s", low_open=False)
        if not (math.isfinite(torso_pitch) and 0.0 <= torso_pitch <= 1.0):
            raise ValueError(f"torso_pitch must be in [0, 1] rad, got {torso_pitch!r}")
        times = (start_time, start_time + reach_time, start_time + reach_time + hold_time,
                 start_time + reach_time + hold_time + return_time)
        rest = standing_pose(x, y, heading)
        reach = rest.copy()
        reach[_I["torso_pitch"]] = torso_pitch
        skeleton = Skeleton(height, floor_z)
        i = _ARM[arm]
        reach[i:i + 3] = _arm_ik(skeleton, reach, arm, goal)
        self._params = np.array([*times, *rest, *(reach - rest)])
        self.hand_position = skeleton.keypoints(reach)[KEYPOINT_INDEX[f"{arm}_hand"]].copy()

    _kernel = staticmethod(_reach_into_workspace)


class RandomWalk(Script):
    """Wanders inside a rectangle of the cell, facing the robot base, seeded by ``rng``.

    x(t) = x_c + A_x sum_k w_k sin(omega_k t + phi_k) (and y alike): ``n_terms`` sinusoids per
    axis with periods drawn from ``period_range``, random phases and weights w_k summing to
    one, A = half the side of the rectangle: the torso never leaves ``x_range`` x
    ``y_range``. If the bound sqrt((A_x sum w omega)^2 + (A_y sum w omega)^2) on the speed
    exceeds ``max_speed``, time is slowed uniformly until it does not. The rectangle must
    stay at least ``keep_out_radius`` from the robot base (the torso's centre never comes
    closer). Random numbers are drawn at construction only, in a fixed order.
    """

    random = True

    def __init__(self, rng: np.random.Generator, x_range: Sequence[float] = (1.1, 1.9),
                 y_range: Sequence[float] = (-1.3, 1.1), keep_out_radius: float = 1.0,
                 max_speed: float = MAX_SPEED, n_terms: int = 4,
                 period_range: Sequence[float] = (4.0, 16.0)) -> None:
        _generator(rng)
        (x_lo, x_hi), (y_lo, y_hi) = _interval(x_range, "x_range"), _interval(y_range, "y_range")
        p_lo, p_hi = _interval(period_range, "period_range", allow_equal=True)
        if p_lo <= 0.0:
            raise ValueError(f"period_range must be > 0 s, got {period_range!r}")
        _in_range(keep_out_radius, "keep_out_radius", 0.0, math.inf, "m", low_open=False)
        _in_range(max_speed, "max_speed", 0.0, MAX_SPEED, "m/s")
        if not (isinstance(n_terms, Integral) and 1 <= n_terms <= 32):
            raise ValueError(f"n_terms must be an int in [1, 32], got {n_terms!r}")
        nearest = math.hypot(min(max(0.0, x_lo), x_hi), min(max(0.0, y_lo), y_hi))
        if nearest < keep_out_radius:
            raise ValueError(f"x_range x y_range comes {nearest:.3f} m from the robot base, "
                             f"inside keep_out_radius {keep_out_radius}")
        cx, cy = 0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi)
        half = (0.5 * (x_hi - x_lo), 0.5 * (y_hi - y_lo))
        omega = 2.0 * math.pi / rng.uniform(p_lo, p_hi, size=(2, n_terms))
        phase = rng.uniform(0.0, 2.0 * math.pi, size=(2, n_terms))
        weight = rng.uniform(0.2, 1.0, size=(2, n_terms))
        amplitude = weight / weight.sum(axis=1, keepdims=True) * np.array(half)[:, None]
        bound = math.hypot(*(amplitude * omega).sum(axis=1))
        omega *= min(1.0, max_speed / bound)
        # [centre x, y, base heading, (amplitude, omega, phase) of each term, x's then y's]
        self._params = np.array([cx, cy, math.atan2(cy, cx) + math.pi,
                                 *np.stack([amplitude, omega, phase], axis=-1).ravel()])

    _kernel = staticmethod(_random_walk)


SCRIPTS: dict[str, type[Script]] = {
    "static": Static,
    "walk_in_and_leave": WalkInAndLeave,
    "varied_walk_in": VariedWalkIn,
    "reach_into_workspace": ReachIntoWorkspace,
    "random_walk": RandomWalk,
}


def register_script(name: str, cls: type[Script]) -> None:
    """Make the Script subclass ``cls`` available as ``name`` (to make_script and the envs'
    ``human_script``); ValueError if ``name`` is taken by another class."""
    if not (isinstance(cls, type) and issubclass(cls, Script)):
        raise ValueError(f"cls must be a subclass of Script, got {cls!r}")
    if SCRIPTS.get(name, cls) is not cls:
        raise ValueError(f"another script is registered as {name!r}")
    SCRIPTS[name] = cls


def make_script(name: str, rng: np.random.Generator | None = None, **params) -> Script:
    """The script ``name`` of SCRIPTS with keyword ``params``.

    ``rng`` (the env's ``np_random``) is required by the random scripts (``random_walk``,
    ``varied_walk_in``) and ignored by the deterministic ones.
    """
    if name not in SCRIPTS:
        raise ValueError(f"unknown script {name!r}; known scripts: {', '.join(SCRIPTS)}")
    cls = SCRIPTS[name]
    return cls(rng, **params) if cls.random else cls(**params)


class _Leg:
    """A straight walk from p0 to p1 with raised-cosine speed ramps."""

    def __init__(self, p0: tuple[float, float], p1: tuple[float, float], speed: float,
                 ramp: float, name: str) -> None:
        self.length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        if self.length < speed * ramp:
            raise ValueError(f"{name} must be at least speed * ramp = {speed * ramp:.3f} m from "
                             f"work_position, got {self.length:.3f} m")
        self.x0, self.y0 = p0
        self.ux, self.uy = (p1[0] - p0[0]) / self.length, (p1[1] - p0[1]) / self.length
        self.duration = self.length / speed + ramp
        # the kernels' view of the leg, in the order _travel reads it
        self.params = np.array([self.x0, self.y0, self.ux, self.uy, self.length, speed, ramp,
                                self.duration])

    def time_to(self, distance: float) -> float:
        """When the walk has covered ``distance`` (bisection on the monotone travel)."""
        lo, hi = 0.0, self.duration
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _travel(self.params, mid)[0] < distance else (lo, mid)
        return 0.5 * (lo + hi)


def _cross(leg: _Leg, radius: float) -> float:
    """Distance along ``leg`` at which it crosses the circle |p| = radius (exactly once)."""
    # |p0 + s u|^2 = r^2: s^2 + 2 b s + c = 0
    b = leg.x0 * leg.ux + leg.y0 * leg.uy
    c = leg.x0 * leg.x0 + leg.y0 * leg.y0 - radius * radius
    root = math.sqrt(b * b - c)
    return -b - root if c > 0.0 else -b + root


def _arm_ik(skeleton: Skeleton, pose: list[float], arm: str, goal: tuple[float, ...]
            ) -> tuple[float, float, float]:
    """(azimuth, elevation, elbow) putting the hand centre on ``goal`` (or toward it)."""
    kp = skeleton.keypoints(pose)
    shoulder = kp[KEYPOINT_INDEX[f"{arm}_shoulder"]]
    heading, pitch = pose[_I["heading"]], pose[_I["torso_pitch"]]
    ch, sh, cp, sp = math.cos(heading), math.sin(heading), math.cos(pitch), math.sin(pitch)
    d = np.asarray(goal) - shoulder
    forward = d @ np.array([cp * ch, cp * sh, -sp])
    left = d @ np.array([-sh, ch, 0.0])
    up = d @ np.array([sp * ch, sp * sh, cp])
    outward = left if arm == "left" else -left
    dims = skeleton.dims
    l1, l2 = dims.length("upper_arm"), dims.length("forearm") + 0.5 * dims.length("hand")
    rho = math.hypot(forward, outward)
    dist = min(math.hypot(rho, up), 0.999 * (l1 + l2))
    dist = max(dist, abs(l1 - l2) + 1e-6)
    elbow = math.acos(max(-1.0, min(1.0, (dist * dist - l1 * l1 - l2 * l2) / (2.0 * l1 * l2))))
    beta = math.atan2(rho, -up)  # direction to the goal, from hanging down
    elevation = beta - math.atan2(l2 * math.sin(elbow), l1 + l2 * math.cos(elbow))
    return math.atan2(outward, forward), elevation, elbow


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def _generator(rng) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")


def _finite(value: float, name: str) -> None:
    if not (isinstance(value, Real) and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


def _in_range(value: float, name: str, low: float, high: float, unit: str,
              low_open: bool = True) -> None:
    ok = isinstance(value, Real) and math.isfinite(value) and value <= high and (
        value > low if low_open else value >= low)
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}] {unit}, got {value!r}")


def _point(value: Sequence[float], name: str, size: int) -> tuple[float, ...]:
    try:
        point = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        point = ()
    if len(point) != size or not all(math.isfinite(v) for v in point):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return point


def _interval(value: Sequence[float], name: str, allow_equal: bool = False) -> tuple[float, float]:
    lo, hi = _point(value, name, 2)
    if not (lo < hi or (allow_equal and lo == hi)):
        raise ValueError(f"{name} must be (low, high) with low < high, got {value!r}")
    return lo, hi
