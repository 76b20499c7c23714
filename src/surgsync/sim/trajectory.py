"""Ground-truth arm motion of the simulator: a bit-exact mirror of src/sim/trajectory.cpp.

Every operation below happens in the same order as in the C++ file, on IEEE doubles, so that
``arm_state(arm, t_ns)`` equals what ``dvrk_sim`` published for the sample at ``t_ns`` exactly
(checked by test/python/test_sim_trajectory.py against the C++ library). Change both together.
An ``OperatorProfile`` (``operator_profile(name, operator_seed)``; docs/skill_assessment.md)
changes how the PSMs move, as dvrk_sim's ``~operator_profile`` / ``~operator_seed`` do.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

TRAJECTORY_PERIOD_NS = 600_000_000_000
DEFAULT_SEED = 20240613
PSM_WRIST_TO_TIP_M = 0.009
ARMS = ("PSM1", "PSM2", "PSM3", "ECM")
PSMS = ("PSM1", "PSM2", "PSM3")
JOINT_NAMES = {
    "PSM": ("outer_yaw", "outer_pitch", "outer_insertion", "outer_roll", "outer_wrist_pitch",
            "outer_wrist_yaw"),
    "ECM": ("outer_yaw", "outer_pitch", "insertion", "outer_roll"),
}

_MASK64 = (1 << 64) - 1
_TWO_PI = 6.283185307179586
_PERIOD_S = 600.0
_HARMONICS = 3


class UnknownArmError(ValueError):
    """An arm name outside PSM1, PSM2, PSM3, ECM."""


class UnknownProfileError(ValueError):
    """An operator profile name outside PROFILE_NAMES."""


PROFILE_NAMES = ("none", "novice", "intermediate", "expert")
# latent skill at the centre of each level; a seed draws the operator's skill in centre +- spread
PROFILE_LEVELS = {"novice": 0.2, "intermediate": 0.5, "expert": 0.8}
SKILL_SPREAD = 0.12
_PAUSE_PERIOD_NS = 6_000_000_000
_PAUSE_RAMP_NS = 250_000_000  # slowing down and starting again
_TREMOR_CYCLES = 5400  # per 600 s: 9 Hz
_PROFILE_SKILL_SALT = 0xA24BAED4963EE407
_PROFILE_TREMOR_SALT = 0x5851F42D4C957F2D


class OperatorProfile(NamedTuple):
    """How a simulated operator moves the PSMs (include/surgsync/sim/trajectory.h)."""
    name: str = "none"
    skill: float = -1.0            # latent skill 0 (worst) .. 1 (best); < 0: no profile
    path_scale: float = 1.0        # PSM joint amplitudes x this (path economy)
    speed_permille: int = 1000     # PSM harmonic frequencies x this / 1000 (speed)
    jaw_permille: int = 1000       # jaw harmonic frequencies x this / 1000 (jaw use)
    tremor_rad: float = 0.0        # ~9 Hz tremor amplitude on yaw, pitch and wrist joints
    pause_period_ns: int = 0       # every period the operator slows to a halt, holds, resumes
    pause_ns: int = 0              # length of that window, ramps included
    operator_seed: int = 0

    @property
    def active(self) -> bool:
        return self.skill >= 0.0


def _round_half_up(x: float) -> int:
    return int(math.floor(x + 0.5))


def operator_profile(name: str = "none", operator_seed: int = 0) -> OperatorProfile:
    """The profile of a level for an operator seed, as the C++ ``operatorProfile``."""
    operator_seed = int(operator_seed) & _MASK64
    if name == "none":
        return OperatorProfile(operator_seed=operator_seed)
    if name not in PROFILE_LEVELS:
        raise UnknownProfileError(f"unknown operator profile {name!r}: use one of "
                                  f"{', '.join(PROFILE_NAMES)}")
    rng = SplitMix64(operator_seed ^ _PROFILE_SKILL_SALT)
    skill = PROFILE_LEVELS[name] + SKILL_SPREAD * (2.0 * rng.uniform() - 1.0)
    lack = 1.0 - skill
    return OperatorProfile(name=name, skill=skill, path_scale=1.0 + 0.8 * lack,
                           speed_permille=_round_half_up(800.0 + 300.0 * skill),
                           jaw_permille=_round_half_up(1000.0 + 1000.0 * lack),
                           tremor_rad=0.0002 + 0.0015 * lack, pause_period_ns=_PAUSE_PERIOD_NS,
                           pause_ns=_round_half_up(0.6e9 + 2.4e9 * lack),
                           operator_seed=operator_seed)


class SplitMix64:
    """splitmix64, as src/sim/seeded_random.h."""

    def __init__(self, seed: int):
        self._state = seed & _MASK64

    def next(self) -> int:
        self._state = (self._state + 0x9E3779B97F4A7C15) & _MASK64
        z = self._state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
        return z ^ (z >> 31)

    def uniform(self) -> float:
        return float(self.next() >> 11) * (1.0 / 9007199254740992.0)

    def uniform_int(self, lo: int, hi: int) -> int:
        return lo + self.next() % (hi - lo + 1)


class _JointRange(NamedTuple):
    centre: float
    amplitude: float
    inertia: float
    damping: float


_PSM_JOINTS = (_JointRange(0.0, 0.25, 0.02, 0.05), _JointRange(0.0, 0.20, 0.02, 0.05),
               _JointRange(0.111, 0.02, 0.5, 2.0), _JointRange(0.0, 1.2, 0.001, 0.01),
               _JointRange(0.0, 0.5, 0.001, 0.01), _JointRange(0.0, 0.5, 0.001, 0.01))
_PSM_CYCLES = (60, 240)
_JAW = _JointRange(0.5, 0.45, 0.001, 0.01)
_JAW_CYCLES = (90, 300)
_ECM_JOINTS = (_JointRange(0.0, 0.02, 0.05, 0.2), _JointRange(0.0, 0.02, 0.05, 0.2),
               _JointRange(0.05, 0.003, 1.0, 5.0), _JointRange(0.0, 0.05, 0.01, 0.05))
_ECM_CYCLES = (12, 60)

# (kind, axis, joint index or offset): revolute "R", prismatic "P", fixed translation "F"
_PSM_CHAIN = (("R", 1, 0), ("R", 0, 1), ("P", 2, 2), ("R", 2, 3), ("R", 1, 4), ("R", 0, 5),
              ("F", 2, PSM_WRIST_TO_TIP_M))
_ECM_CHAIN = (("R", 1, 0), ("R", 0, 1), ("P", 2, 2), ("R", 2, 3))

Vec3 = Tuple[float, float, float]
Quat = Tuple[float, float, float, float]


class ArmState(NamedTuple):
    """One sample of an arm. Joint angles in rad (insertion in m); pose of the tool tip (PSM) or
    camera tip (ECM) in the arm base frame; twist = (d position/dt, omega) in the base frame."""
    position: Tuple[float, ...]
    velocity: Tuple[float, ...]
    effort: Tuple[float, ...]
    position_m: Vec3
    orientation_xyzw: Quat
    linear_mps: Vec3
    angular_radps: Vec3
    jaw_position_rad: float
    jaw_velocity_radps: float
    jaw_effort: float


def _check_arm(arm: str) -> int:
    if arm not in ARMS:
        raise UnknownArmError(f"unknown arm {arm!r}: use one of {', '.join(ARMS)}")
    return ARMS.index(arm)


def is_psm(arm: str) -> bool:
    return _check_arm(arm) < 3


def joint_names(arm: str) -> Tuple[str, ...]:
    return JOINT_NAMES["PSM" if is_psm(arm) else "ECM"]


class _Motion(NamedTuple):
    centre: float
    inertia: float
    damping: float
    harmonics: Tuple[Tuple[int, float, float], ...]  # (cycles per period, amplitude, phase)
    tremor: Tuple[int, float, float] = (0, 0.0, 0.0)  # evaluated at real (unwarped) time


def _draw(rng: SplitMix64, rng_range: _JointRange, cycles: Tuple[int, int]) -> _Motion:
    drawn = []
    weights = []
    for _ in range(_HARMONICS):
        k = rng.uniform_int(cycles[0], cycles[1])
        weights.append(0.25 + 0.75 * rng.uniform())
        drawn.append((k, _TWO_PI * rng.uniform()))
    weight_sum = weights[0] + weights[1] + weights[2]
    harmonics = tuple((k, rng_range.amplitude * w / weight_sum, phase)
                      for (k, phase), w in zip(drawn, weights))
    return _Motion(rng_range.centre, rng_range.inertia, rng_range.damping, harmonics)


def _add_harmonic(d, cycles: int, amplitude: float, phase_rad: float, in_period_ns: int):
    phase_ns = (cycles * in_period_ns) % TRAJECTORY_PERIOD_NS
    theta = _TWO_PI * (float(phase_ns) / float(TRAJECTORY_PERIOD_NS)) + phase_rad
    omega = _TWO_PI * float(cycles) / _PERIOD_S
    s = math.sin(theta)
    c = math.cos(theta)
    d[0] += amplitude * s
    d[1] += amplitude * omega * c
    d[2] -= amplitude * omega * omega * s


def _evaluate(motion: _Motion, t_ns: int) -> Tuple[float, float, float]:
    in_period_ns = t_ns % TRAJECTORY_PERIOD_NS  # Python's % is already non-negative
    d = [motion.centre, 0.0, 0.0]
    for cycles, amplitude, phase_rad in motion.harmonics:
        _add_harmonic(d, cycles, amplitude, phase_rad, in_period_ns)
    return d[0], d[1], d[2]


def _warp(profile: OperatorProfile, t_ns: int) -> Tuple[int, float, float]:
    """Pause time warp (ArmTrajectory::warp): warped time, its rate and the rate's derivative."""
    if profile.pause_ns <= 0:
        return t_ns, 1.0, 0.0
    period = profile.pause_period_ns
    n, r = divmod(t_ns, period)  # floor division, r >= 0: as the C++ after its correction
    ramp = _PAUSE_RAMP_NS
    length = profile.pause_ns
    base = n * (period - (length - ramp))
    if r >= length:
        return base + r - (length - ramp), 1.0, 0.0
    ramp_d = float(ramp)
    k = _TWO_PI * 0.5 / ramp_d
    g, g_dot = 1.0, 0.0
    if r < ramp:
        x = float(r)
        s = math.sin(k * x)
        lost = 0.5 * x - ramp_d / _TWO_PI * s
        g = 0.5 - 0.5 * math.cos(k * x)
        g_dot = k * 1e9 * 0.5 * s
    elif r < length - ramp:
        lost = 0.5 * ramp_d + float(r - ramp)
    else:
        y = float(r - (length - ramp))
        s = math.sin(k * y)
        lost = 0.5 * ramp_d + float(length - 2 * ramp) + 0.5 * y + ramp_d / _TWO_PI * s
        g = 0.5 + 0.5 * math.cos(k * y)
        g_dot = -(k * 1e9 * 0.5 * s)
    return base + r - _round_half_up(lost), 1.0 - g, -g_dot


def _evaluate_warped(profile: OperatorProfile, motion: _Motion, warp, t_ns: int):
    d = _evaluate(motion, warp[0])
    if not profile.active:
        return d
    velocity = d[1]
    d = [d[0], velocity * warp[1], d[2] * warp[1] * warp[1] + velocity * warp[2]]
    if motion.tremor[1] != 0.0:
        _add_harmonic(d, motion.tremor[0], motion.tremor[1], motion.tremor[2],
                      t_ns % TRAJECTORY_PERIOD_NS)
    return d[0], d[1], d[2]


def _scale_cycles(cycles: int, permille: int) -> int:
    return max(1, (cycles * permille + 500) // 1000)


def _apply_profile(arm_index: int, seed: int, profile: OperatorProfile, joints, jaw):
    """ArmTrajectory::applyProfile: the profile's changes to the drawn reference motion."""
    rng = SplitMix64(((profile.operator_seed ^ seed) & _MASK64)
                     ^ (((arm_index + 1) * 0x9E3779B97F4A7C15) & _MASK64) ^ _PROFILE_TREMOR_SALT)
    changed = []
    for j, motion in enumerate(joints):
        harmonics = tuple((_scale_cycles(k, profile.speed_permille), a * profile.path_scale, p)
                          for k, a, p in motion.harmonics)
        phase_rad = _TWO_PI * rng.uniform()
        tremor = motion.tremor
        if j not in (2, 3):
            tremor = (_TREMOR_CYCLES + 60 * j, profile.tremor_rad, phase_rad)
        changed.append(motion._replace(harmonics=harmonics, tremor=tremor))
    jaw = jaw._replace(harmonics=tuple((_scale_cycles(k, profile.jaw_permille), a, p)
                                       for k, a, p in jaw.harmonics))
    return tuple(changed), jaw


def _multiply(a: Quat, b: Quat) -> Quat:
    return (a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
            a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
            a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
            a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2])


def _cross(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rotate(q: Quat, v: Sequence[float]) -> Vec3:
    """Rotate v by the unit quaternion q (x, y, z, w)."""
    u = (q[0], q[1], q[2])
    uv = _cross(u, v)
    t = (2.0 * uv[0], 2.0 * uv[1], 2.0 * uv[2])
    ut = _cross(u, t)
    return (v[0] + q[3] * t[0] + ut[0], v[1] + q[3] * t[1] + ut[1], v[2] + q[3] * t[2] + ut[2])


def _unit_axis(axis: int) -> Vec3:
    e = [0.0, 0.0, 0.0]
    e[axis] = 1.0
    return tuple(e)


def _axis_angle(axis: int, angle_rad: float) -> Quat:
    half = angle_rad * 0.5
    q = [0.0, 0.0, 0.0, math.cos(half)]
    q[axis] = math.sin(half)
    return tuple(q)


def forward_kinematics(arm: str, q: Sequence[float], dq: Sequence[float]):
    """Remote-centre-of-motion kinematics: (position_m, orientation_xyzw, linear, angular)."""
    chain = _PSM_CHAIN if is_psm(arm) else _ECM_CHAIN
    axes = []
    orientation: Quat = (0.0, 0.0, 0.0, 1.0)
    position: Vec3 = (0.0, 0.0, 0.0)
    for kind, axis_index, ref in chain:
        axis = rotate(orientation, _unit_axis(axis_index))
        if kind == "R":
            axes.append((True, axis, position, dq[ref]))
            orientation = _multiply(orientation, _axis_angle(axis_index, q[ref]))
        else:
            length = q[ref] if kind == "P" else ref
            if kind == "P":
                axes.append((False, axis, position, dq[ref]))
            position = (position[0] + axis[0] * length, position[1] + axis[1] * length,
                        position[2] + axis[2] * length)
    linear = [0.0, 0.0, 0.0]
    angular = [0.0, 0.0, 0.0]
    for revolute, axis, origin, rate in axes:
        v = axis
        if revolute:
            lever = (position[0] - origin[0], position[1] - origin[1], position[2] - origin[2])
            v = _cross(axis, lever)
            for k in range(3):
                angular[k] += axis[k] * rate
        for k in range(3):
            linear[k] += v[k] * rate
    return position, orientation, tuple(linear), tuple(angular)


class ArmTrajectory:
    """The seeded motion of one arm; ``at(t_ns)`` is a pure function of absolute time."""

    def __init__(self, arm: str, seed: int = DEFAULT_SEED,
                 profile: Optional[OperatorProfile] = None):
        index = _check_arm(arm)
        self.arm = arm
        seed = int(seed) & _MASK64
        rng = SplitMix64(seed ^ (((index + 1) * 0x9E3779B97F4A7C15) & _MASK64))
        joints, cycles = (_PSM_JOINTS, _PSM_CYCLES) if index < 3 else (_ECM_JOINTS, _ECM_CYCLES)
        self._joints = tuple(_draw(rng, joint, cycles) for joint in joints)
        self._jaw = _draw(rng, _JAW, _JAW_CYCLES)
        # the operator moves the PSMs only
        self.profile = profile if profile is not None and index < 3 else OperatorProfile()
        if self.profile.active:
            self._joints, self._jaw = _apply_profile(index, seed, self.profile, self._joints,
                                                     self._jaw)

    def at(self, t_ns: int) -> ArmState:
        t_ns = int(t_ns)
        warp = _warp(self.profile, t_ns)
        values = [_evaluate_warped(self.profile, motion, warp, t_ns) for motion in self._joints]
        position = tuple(v[0] for v in values)
        velocity = tuple(v[1] for v in values)
        effort = tuple(m.inertia * v[2] + m.damping * v[1] for m, v in zip(self._joints, values))
        pose_position, orientation, linear, angular = forward_kinematics(self.arm, position,
                                                                         velocity)
        jaw = (0.0, 0.0, 0.0)
        jaw_effort = 0.0
        if is_psm(self.arm):
            jaw = _evaluate_warped(self.profile, self._jaw, warp, t_ns)
            jaw_effort = self._jaw.inertia * jaw[2] + self._jaw.damping * jaw[1]
        return ArmState(position, velocity, effort, pose_position, orientation, linear, angular,
                        jaw[0], jaw[1], jaw_effort)


_TRAJECTORIES = {}


def arm_state(arm: str, t_ns: int, seed: int = DEFAULT_SEED,
              profile: Optional[OperatorProfile] = None) -> ArmState:
    """The true state of ``arm`` at ``t_ns`` (int nanoseconds) for the simulator's ``seed`` (and
    operator ``profile``; None: none)."""
    key = (arm, seed, profile)
    if key not in _TRAJECTORIES:
        _TRAJECTORIES[key] = ArmTrajectory(arm, seed, profile)
    return _TRAJECTORIES[key].at(t_ns)
