// Ground-truth arm motion; mirrored operation for operation by src/surgsync/sim/trajectory.py.
#include "surgsync/sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "surgsync/sim/seeded_random.h"

namespace surgsync {
namespace sim {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kPeriodS = 600.0;  // kTrajectoryPeriodNs in seconds, for angular frequencies

struct JointRange {
  double centre;
  double amplitude;  // the sum of the three harmonic amplitudes
  double inertia;
  double damping;
};

struct MotionSpec {
  std::vector<JointRange> joints;
  int64_t min_cycles;  // per kTrajectoryPeriodNs: 60 cycles per 600 s = 0.1 Hz
  int64_t max_cycles;
};

// PSM: tip around 0.12 m from the remote centre of motion, sweeping a few cm.
const MotionSpec kPsmMotion{{{0.0, 0.25, 0.02, 0.05},     // outer_yaw, rad
                             {0.0, 0.20, 0.02, 0.05},     // outer_pitch, rad
                             {0.111, 0.02, 0.5, 2.0},     // outer_insertion, m
                             {0.0, 1.2, 0.001, 0.01},     // outer_roll, rad
                             {0.0, 0.5, 0.001, 0.01},     // outer_wrist_pitch, rad
                             {0.0, 0.5, 0.001, 0.01}},    // outer_wrist_yaw, rad
                            60, 240};
const JointRange kJawRange{0.5, 0.45, 0.001, 0.01};  // rad: opens to 0.95, closes to 0.05
const MotionSpec kJawMotion{{kJawRange}, 90, 300};
// ECM: the endoscope holder barely moves (the rendered camera stays at its registered pose).
const MotionSpec kEcmMotion{{{0.0, 0.02, 0.05, 0.2},
                             {0.0, 0.02, 0.05, 0.2},
                             {0.05, 0.003, 1.0, 5.0},
                             {0.0, 0.05, 0.01, 0.05}},
                            12, 60};

const std::array<ArmSpec, 4> kArmSpecs{{{Arm::PSM1, "PSM1", 6, true},
                                        {Arm::PSM2, "PSM2", 6, true},
                                        {Arm::PSM3, "PSM3", 6, true},
                                        {Arm::ECM, "ECM", 4, false}}};

enum class ElementKind { kRevolute, kPrismatic, kFixed };
struct ChainElement {
  ElementKind kind;
  int axis;         // 0 x, 1 y, 2 z, in the frame after the previous elements
  int joint;        // joint index (revolute, prismatic)
  double offset_m;  // fixed translation
};
const std::vector<ChainElement> kPsmChain{{ElementKind::kRevolute, 1, 0, 0.0},
                                          {ElementKind::kRevolute, 0, 1, 0.0},
                                          {ElementKind::kPrismatic, 2, 2, 0.0},
                                          {ElementKind::kRevolute, 2, 3, 0.0},
                                          {ElementKind::kRevolute, 1, 4, 0.0},
                                          {ElementKind::kRevolute, 0, 5, 0.0},
                                          {ElementKind::kFixed, 2, 0, kPsmWristToTipM}};
const std::vector<ChainElement> kEcmChain{{ElementKind::kRevolute, 1, 0, 0.0},
                                          {ElementKind::kRevolute, 0, 1, 0.0},
                                          {ElementKind::kPrismatic, 2, 2, 0.0},
                                          {ElementKind::kRevolute, 2, 3, 0.0}};

Quat multiply(const Quat& a, const Quat& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u{q[0], q[1], q[2]};
  const Vec3 uv = cross(u, v);
  const Vec3 t{2.0 * uv[0], 2.0 * uv[1], 2.0 * uv[2]};
  const Vec3 ut = cross(u, t);
  return {v[0] + q[3] * t[0] + ut[0], v[1] + q[3] * t[1] + ut[1], v[2] + q[3] * t[2] + ut[2]};
}

Vec3 unitAxis(int axis) {
  Vec3 e{0.0, 0.0, 0.0};
  e[axis] = 1.0;
  return e;
}

Quat axisAngle(int axis, double angle_rad) {
  const double half = angle_rad * 0.5;
  Quat q{0.0, 0.0, 0.0, std::cos(half)};
  q[axis] = std::sin(half);
  return q;
}

uint64_t armStreamSeed(uint64_t seed, Arm arm) {
  return seed ^ ((static_cast<uint64_t>(arm) + 1) * 0x9E3779B97F4A7C15ULL);
}

// Operator profiles: the centre of each level's latent skill; a seed draws the operator's skill
// within centre +- kSkillSpread, so that operators of one level differ (and scores can rank them).
struct ProfileLevel {
  const char* name;
  double centre;
};
const std::array<ProfileLevel, 3> kProfileLevels{
    {{"novice", 0.2}, {"intermediate", 0.5}, {"expert", 0.8}}};
constexpr double kSkillSpread = 0.12;
constexpr int64_t kPausePeriodNs = 6'000'000'000;
constexpr int64_t kPauseRampNs = 250'000'000;  // slowing down and starting again
constexpr int64_t kTremorCycles = 5400;  // per 600 s: 9 Hz, physiological tremor
constexpr uint64_t kProfileSkillSalt = 0xA24BAED4963EE407ULL;
constexpr uint64_t kProfileTremorSalt = 0x5851F42D4C957F2DULL;

// floor(x + 0.5): written the same way in Python (its round() rounds half to even).
int64_t roundHalfUp(double x) { return static_cast<int64_t>(std::floor(x + 0.5)); }

int64_t inPeriod(int64_t t_ns) {
  int64_t in_period_ns = t_ns % kTrajectoryPeriodNs;
  if (in_period_ns < 0) in_period_ns += kTrajectoryPeriodNs;
  return in_period_ns;
}

int64_t scaleCycles(int64_t cycles, int64_t permille) {
  return std::max<int64_t>(1, (cycles * permille + 500) / 1000);
}

}  // namespace

const char* operatorProfileNames() { return "none, novice, intermediate, expert"; }

std::optional<OperatorProfile> operatorProfile(const std::string& name, uint64_t operator_seed) {
  OperatorProfile profile;
  profile.operator_seed = operator_seed;
  if (name == "none") return profile;
  for (const ProfileLevel& level : kProfileLevels) {
    if (name != level.name) continue;
    SplitMix64 rng(operator_seed ^ kProfileSkillSalt);
    const double skill = level.centre + kSkillSpread * (2.0 * rng.uniform() - 1.0);
    const double lack = 1.0 - skill;
    profile.name = name;
    profile.skill = skill;
    profile.path_scale = 1.0 + 0.8 * lack;
    profile.speed_permille = roundHalfUp(800.0 + 300.0 * skill);
    profile.jaw_permille = roundHalfUp(1000.0 + 1000.0 * lack);
    profile.tremor_rad = 0.0002 + 0.0015 * lack;
    profile.pause_period_ns = kPausePeriodNs;
    profile.pause_ns = roundHalfUp(0.6e9 + 2.4e9 * lack);  // >= 2 ramps
    return profile;
  }
  return std::nullopt;
}

const std::array<ArmSpec, 4>& armSpecs() { return kArmSpecs; }

const ArmSpec& armSpec(Arm arm) { return kArmSpecs[static_cast<size_t>(arm)]; }

std::optional<Arm> armFromName(const std::string& name) {
  for (const ArmSpec& spec : kArmSpecs) {
    if (name == spec.name) return spec.arm;
  }
  return std::nullopt;
}

const std::vector<std::string>& jointNames(Arm arm) {
  static const std::vector<std::string> kPsm{"outer_yaw",  "outer_pitch",       "outer_insertion",
                                             "outer_roll", "outer_wrist_pitch", "outer_wrist_yaw"};
  static const std::vector<std::string> kEcm{"outer_yaw", "outer_pitch", "insertion", "outer_roll"};
  return armSpec(arm).is_psm ? kPsm : kEcm;
}

ArmTrajectory::ArmTrajectory(Arm arm, uint64_t seed, const OperatorProfile& profile) : arm_(arm) {
  if (armSpec(arm).is_psm) profile_ = profile;  // the operator moves the PSMs only
  SplitMix64 rng(armStreamSeed(seed, arm));
  auto draw = [&rng](const JointRange& range, int64_t min_cycles, int64_t max_cycles) {
    JointMotion motion{range.centre, range.inertia, range.damping, {}};
    std::array<double, kHarmonicsPerJoint> weights{};
    for (int h = 0; h < kHarmonicsPerJoint; ++h) {
      motion.harmonics[h].cycles_per_period = rng.uniformInt(min_cycles, max_cycles);
      weights[h] = 0.25 + 0.75 * rng.uniform();
      motion.harmonics[h].phase_rad = kTwoPi * rng.uniform();
    }
    const double weight_sum = weights[0] + weights[1] + weights[2];
    for (int h = 0; h < kHarmonicsPerJoint; ++h) {
      motion.harmonics[h].amplitude = range.amplitude * weights[h] / weight_sum;
    }
    return motion;
  };
  const MotionSpec& spec = armSpec(arm).is_psm ? kPsmMotion : kEcmMotion;
  for (const JointRange& range : spec.joints) {
    joints_.push_back(draw(range, spec.min_cycles, spec.max_cycles));
  }
  jaw_ = draw(kJawRange, kJawMotion.min_cycles, kJawMotion.max_cycles);
  applyProfile(seed);
}

// The profile's changes to the drawn reference motion; its own generator, so that the reference
// draws (and so the motion without a profile) stay what they were.
void ArmTrajectory::applyProfile(uint64_t seed) {
  if (!profile_.active()) return;
  SplitMix64 rng(armStreamSeed(profile_.operator_seed ^ seed, arm_) ^ kProfileTremorSalt);
  for (size_t j = 0; j < joints_.size(); ++j) {
    JointMotion& motion = joints_[j];
    for (Harmonic& h : motion.harmonics) {
      h.amplitude *= profile_.path_scale;
      h.cycles_per_period = scaleCycles(h.cycles_per_period, profile_.speed_permille);
    }
    const double phase_rad = kTwoPi * rng.uniform();
    // tremor shows at the tip through yaw, pitch and the wrist, not insertion or roll
    if (j != 2 && j != 3) {
      motion.tremor = {kTremorCycles + 60 * static_cast<int64_t>(j), profile_.tremor_rad, phase_rad};
    }
  }
  for (Harmonic& h : jaw_.harmonics) {
    h.cycles_per_period = scaleCycles(h.cycles_per_period, profile_.jaw_permille);
  }
}

namespace {
// Adds one harmonic's value, first and second derivative at in_period_ns to d.
void addHarmonic(int64_t cycles_per_period, double amplitude, double phase_rad,
                 int64_t in_period_ns, std::array<double, 3>* d) {
  // exact phase: cycles * in_period_ns < 6000 * 6e11, far inside int64
  const int64_t phase_ns = (cycles_per_period * in_period_ns) % kTrajectoryPeriodNs;
  const double theta =
      kTwoPi * (static_cast<double>(phase_ns) / static_cast<double>(kTrajectoryPeriodNs)) +
      phase_rad;
  const double omega = kTwoPi * static_cast<double>(cycles_per_period) / kPeriodS;
  const double s = std::sin(theta);
  const double c = std::cos(theta);
  (*d)[0] += amplitude * s;
  (*d)[1] += amplitude * omega * c;
  (*d)[2] -= amplitude * omega * omega * s;
}
}  // namespace

std::array<double, 3> ArmTrajectory::evaluate(const JointMotion& motion, int64_t t_ns) const {
  const int64_t in_period_ns = inPeriod(t_ns);
  std::array<double, 3> d{motion.centre, 0.0, 0.0};
  for (const Harmonic& h : motion.harmonics) {
    addHarmonic(h.cycles_per_period, h.amplitude, h.phase_rad, in_period_ns, &d);
  }
  return d;
}

// Pauses: in the first pause_ns (L) of every pause period the operator's clock slows to a halt,
// holds and starts again: rate = 1 - g, g rising (1 - cos(pi x / R)) / 2 over the ramp R, 1 while
// holding, falling back over the last R. The clock loses the integral of g, L - R per period, in
// closed form; warped time is rounded to whole ns, so the harmonics keep their exact int64 phases.
ArmTrajectory::Warp ArmTrajectory::warp(int64_t t_ns) const {
  if (profile_.pause_ns <= 0) return {t_ns, 1.0, 0.0};
  const int64_t period = profile_.pause_period_ns;
  int64_t n = t_ns / period;
  int64_t r = t_ns % period;
  if (r < 0) {
    r += period;
    n -= 1;
  }
  const int64_t ramp = kPauseRampNs;
  const int64_t length = profile_.pause_ns;
  const int64_t base = n * (period - (length - ramp));
  if (r >= length) return {base + r - (length - ramp), 1.0, 0.0};
  const double ramp_d = static_cast<double>(ramp);
  const double k = kTwoPi * 0.5 / ramp_d;  // pi / R, per ns
  double lost = 0.0;
  double g = 1.0;
  double g_dot = 0.0;
  if (r < ramp) {
    const double x = static_cast<double>(r);
    const double s = std::sin(k * x);
    lost = 0.5 * x - ramp_d / kTwoPi * s;
    g = 0.5 - 0.5 * std::cos(k * x);
    g_dot = k * 1e9 * 0.5 * s;
  } else if (r < length - ramp) {
    lost = 0.5 * ramp_d + static_cast<double>(r - ramp);
  } else {
    const double y = static_cast<double>(r - (length - ramp));
    const double s = std::sin(k * y);
    lost = 0.5 * ramp_d + static_cast<double>(length - 2 * ramp) + 0.5 * y + ramp_d / kTwoPi * s;
    g = 0.5 + 0.5 * std::cos(k * y);
    g_dot = -(k * 1e9 * 0.5 * s);
  }
  return {base + r - roundHalfUp(lost), 1.0 - g, -g_dot};
}

std::array<double, 3> ArmTrajectory::evaluateWarped(const JointMotion& motion, const Warp& w,
                                                    int64_t t_ns) const {
  std::array<double, 3> d = evaluate(motion, w.tau_ns);
  if (!profile_.active()) return d;  // the reference motion, bit for bit
  const double velocity = d[1];
  d[2] = d[2] * w.rate * w.rate + velocity * w.rate_dot;
  d[1] = velocity * w.rate;
  if (motion.tremor.amplitude != 0.0) {
    addHarmonic(motion.tremor.cycles_per_period, motion.tremor.amplitude, motion.tremor.phase_rad,
                inPeriod(t_ns), &d);
  }
  return d;
}

ArmState ArmTrajectory::at(int64_t t_ns) const {
  ArmState state;
  state.joint_count = static_cast<int>(joints_.size());
  std::array<double, 3> d{};
  const Warp w = warp(t_ns);
  for (int j = 0; j < state.joint_count; ++j) {
    d = evaluateWarped(joints_[j], w, t_ns);
    state.position[j] = d[0];
    state.velocity[j] = d[1];
    state.effort[j] = joints_[j].inertia * d[2] + joints_[j].damping * d[1];
  }
  forwardKinematics(arm_, state.position, state.velocity, &state.pose, &state.twist);
  if (armSpec(arm_).is_psm) {
    d = evaluateWarped(jaw_, w, t_ns);
    state.jaw_position_rad = d[0];
    state.jaw_velocity_radps = d[1];
    state.jaw_effort = jaw_.inertia * d[2] + jaw_.damping * d[1];
  }
  return state;
}

void forwardKinematics(Arm arm, const std::array<double, kMaxJoints>& q,
                       const std::array<double, kMaxJoints>& dq, Pose* pose, Twist* twist) {
  const std::vector<ChainElement>& chain = armSpec(arm).is_psm ? kPsmChain : kEcmChain;
  struct JointAxis {
    bool revolute;
    Vec3 axis;
    Vec3 origin;
    double rate;
  };
  std::array<JointAxis, kMaxJoints> axes{};
  int axis_count = 0;
  Quat orientation{0.0, 0.0, 0.0, 1.0};
  Vec3 position{0.0, 0.0, 0.0};
  for (const ChainElement& element : chain) {
    const Vec3 axis = rotate(orientation, unitAxis(element.axis));
    if (element.kind == ElementKind::kRevolute) {
      axes[axis_count++] = {true, axis, position, dq[element.joint]};
      orientation = multiply(orientation, axisAngle(element.axis, q[element.joint]));
    } else {
      const double length = element.kind == ElementKind::kPrismatic ? q[element.joint]
                                                                      : element.offset_m;
      if (element.kind == ElementKind::kPrismatic) {
        axes[axis_count++] = {false, axis, position, dq[element.joint]};
      }
      position = {position[0] + axis[0] * length, position[1] + axis[1] * length,
                  position[2] + axis[2] * length};
    }
  }
  Vec3 linear{0.0, 0.0, 0.0};
  Vec3 angular{0.0, 0.0, 0.0};
  for (int i = 0; i < axis_count; ++i) {
    const JointAxis& a = axes[i];
    Vec3 v = a.axis;
    if (a.revolute) {
      const Vec3 lever{position[0] - a.origin[0], position[1] - a.origin[1],
                       position[2] - a.origin[2]};
      v = cross(a.axis, lever);
      for (int k = 0; k < 3; ++k) angular[k] += a.axis[k] * a.rate;
    }
    for (int k = 0; k < 3; ++k) linear[k] += v[k] * a.rate;
  }
  pose->position_m = position;
  pose->orientation_xyzw = orientation;
  twist->linear_mps = linear;
  twist->angular_radps = angular;
}

}  // namespace sim
}  // namespace surgsync
