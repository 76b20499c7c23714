// Deterministic ground-truth motion of the simulated arms.
//
// Every joint is a centre plus three sinusoids whose frequencies are integer multiples of
// 1 / kTrajectoryPeriodNs, so the motion repeats exactly every period and the phase of a
// harmonic is computed exactly in int64 as (cycles * (t_ns mod P)) mod P: ground truth is a pure
// function of absolute time, with no start epoch to store. The seed picks the harmonics through
// SplitMix64. An operator profile (below) changes how the PSMs move; without one (the default)
// the motion is the reference motion above. src/surgsync/sim/trajectory.py mirrors this file operation for operation (same
// order of floating-point operations, no FMA), so both give bit-identical doubles.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace surgsync {
namespace sim {

constexpr int64_t kTrajectoryPeriodNs = 600'000'000'000;  // 600 s
constexpr uint64_t kDefaultSeed = 20240613;
constexpr int kMaxJoints = 6;
constexpr int kHarmonicsPerJoint = 3;

enum class Arm { PSM1 = 0, PSM2 = 1, PSM3 = 2, ECM = 3 };

struct ArmSpec {
  Arm arm;
  const char* name;
  int joint_count;
  bool is_psm;  // PSMs have a jaw, a contact input and are drawn in the images
};

// The one table of simulated arms.
const std::array<ArmSpec, 4>& armSpecs();
const ArmSpec& armSpec(Arm arm);
std::optional<Arm> armFromName(const std::string& name);
// Joint names as the dVRK publishes them in JointState.name.
const std::vector<std::string>& jointNames(Arm arm);

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // x, y, z, w

struct Pose {
  Vec3 position_m{};
  Quat orientation_xyzw{0, 0, 0, 1};
};

struct Twist {
  Vec3 linear_mps{};
  Vec3 angular_radps{};
};

struct ArmState {
  int joint_count = 0;
  std::array<double, kMaxJoints> position{};  // rad, insertion in m
  std::array<double, kMaxJoints> velocity{};
  std::array<double, kMaxJoints> effort{};  // N m, N: inertia * acceleration + damping * velocity
  Pose pose;    // tool tip (PSM) or camera tip (ECM) in the arm base frame (remote centre of motion)
  Twist twist;  // spatial twist of that frame, in the base frame: d(position)/dt and omega
  double jaw_position_rad = 0;  // PSM only
  double jaw_velocity_radps = 0;
  double jaw_effort = 0;
};

// How a simulated operator of some skill moves the PSMs (docs/skill_assessment.md). Every field
// derives from one latent skill in [0, 1] (operatorProfile()); the ECM is never affected.
struct OperatorProfile {
  std::string name = "none";       // none | novice | intermediate | expert
  double skill = -1.0;             // latent skill, 0 worst .. 1 best; < 0: no profile
  double path_scale = 1.0;         // PSM joint amplitudes x this (path economy: larger sweeps)
  int64_t speed_permille = 1000;   // PSM joint harmonic frequencies x this / 1000 (speed)
  int64_t jaw_permille = 1000;     // jaw harmonic frequencies x this / 1000 (jaw use)
  double tremor_rad = 0.0;         // amplitude of a ~9 Hz tremor on yaw, pitch and wrist joints
  int64_t pause_period_ns = 0;     // every period the operator slows to a halt, holds, resumes
  int64_t pause_ns = 0;            // length of that window, ramps included (>= 0.5 s, < period)
  uint64_t operator_seed = 0;      // draws the skill within the level's band and tremor phases
  bool active() const { return skill >= 0.0; }
};
// The profile of a level for an operator seed ("none": inactive); nullopt for an unknown name.
std::optional<OperatorProfile> operatorProfile(const std::string& name, uint64_t operator_seed);
// The profile names, for error messages.
const char* operatorProfileNames();

class ArmTrajectory {
 public:
  ArmTrajectory(Arm arm, uint64_t seed, const OperatorProfile& profile = OperatorProfile());
  ArmState at(int64_t t_ns) const;
  Arm arm() const { return arm_; }

 private:
  struct Harmonic {
    int64_t cycles_per_period;
    double amplitude;
    double phase_rad;
  };
  struct JointMotion {
    double centre;
    double inertia;  // effort = inertia * acceleration + damping * velocity
    double damping;
    std::array<Harmonic, kHarmonicsPerJoint> harmonics;
    Harmonic tremor{0, 0.0, 0.0};  // operator tremor, evaluated at real (unwarped) time
  };
  // Time warp of the operator's pauses: warped time, d(warped)/dt, d2(warped)/dt2 (1/s).
  struct Warp {
    int64_t tau_ns;
    double rate;
    double rate_dot;
  };
  Warp warp(int64_t t_ns) const;
  void applyProfile(uint64_t seed);
  // value, first and second time derivative of one joint
  std::array<double, 3> evaluate(const JointMotion& motion, int64_t t_ns) const;
  std::array<double, 3> evaluateWarped(const JointMotion& motion, const Warp& w, int64_t t_ns) const;

  Arm arm_;
  OperatorProfile profile_;
  std::vector<JointMotion> joints_;
  JointMotion jaw_;
};

// Remote-centre-of-motion forward kinematics, also used by the tests.
// PSM: yaw (about y), pitch (about x), insertion (along z), roll (z), wrist pitch (y),
// wrist yaw (x), then a fixed wrist-to-tip offset kPsmWristToTipM along z.
// ECM: yaw, pitch, insertion, roll.
constexpr double kPsmWristToTipM = 0.009;
void forwardKinematics(Arm arm, const std::array<double, kMaxJoints>& q,
                       const std::array<double, kMaxJoints>& dq, Pose* pose, Twist* twist);

}  // namespace sim
}  // namespace surgsync
