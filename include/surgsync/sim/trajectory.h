// Deterministic ground-truth motion of the simulated arms.
//
// Every joint is a centre plus three sinusoids whose frequencies are integer multiples of
// 1 / kTrajectoryPeriodNs, so the motion repeats exactly every period and the phase of a
// harmonic is computed exactly in int64 as (cycles * (t_ns mod P)) mod P: ground truth is a pure
// function of absolute time, with no start epoch to store. The seed picks the harmonics through
// SplitMix64. src/surgsync/sim/trajectory.py mirrors this file operation for operation (same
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

class ArmTrajectory {
 public:
  ArmTrajectory(Arm arm, uint64_t seed);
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
  };
  // value, first and second time derivative of one joint
  std::array<double, 3> evaluate(const JointMotion& motion, int64_t t_ns) const;

  Arm arm_;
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
