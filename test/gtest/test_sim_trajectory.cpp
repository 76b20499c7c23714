// Ground-truth trajectories: determinism, periodicity, kinematic consistency, workspace.
#include <gtest/gtest.h>

#include <cmath>

#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kSecond = 1'000'000'000;
// An absolute time like a real system clock (2026), to exercise the int64 phase arithmetic.
constexpr int64_t kEpochNs = 1'796'000'000LL * kSecond;

double norm3(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

TEST(SimTrajectory, SameSeedSameMotionOtherSeedOtherMotion) {
  const ArmTrajectory a(Arm::PSM1, 7), b(Arm::PSM1, 7), c(Arm::PSM1, 8);
  const ArmState sa = a.at(kEpochNs), sb = b.at(kEpochNs), sc = c.at(kEpochNs);
  for (int j = 0; j < 6; ++j) EXPECT_EQ(sa.position[j], sb.position[j]);
  EXPECT_NE(sa.position[0], sc.position[0]);
}

TEST(SimTrajectory, ArmsMoveDifferently) {
  const ArmState p1 = ArmTrajectory(Arm::PSM1, kDefaultSeed).at(kEpochNs);
  const ArmState p2 = ArmTrajectory(Arm::PSM2, kDefaultSeed).at(kEpochNs);
  EXPECT_NE(p1.position[0], p2.position[0]);
}

TEST(SimTrajectory, RepeatsExactlyEveryPeriod) {
  const ArmTrajectory t(Arm::PSM2, kDefaultSeed);
  for (int64_t offset : {int64_t{0}, 123 * kMs, 77 * kSecond + 3}) {
    const ArmState s0 = t.at(kEpochNs + offset);
    const ArmState s1 = t.at(kEpochNs + offset + kTrajectoryPeriodNs);
    const ArmState sneg = t.at(offset - kTrajectoryPeriodNs);
    const ArmState sref = t.at(offset);
    for (int j = 0; j < 6; ++j) {
      EXPECT_EQ(s0.position[j], s1.position[j]);
      EXPECT_EQ(sneg.position[j], sref.position[j]);
    }
  }
}

TEST(SimTrajectory, JointVelocityIsTheDerivativeOfPosition) {
  const ArmTrajectory t(Arm::PSM1, kDefaultSeed);
  const int64_t h = kMs / 10;
  for (int i = 0; i < 50; ++i) {
    const int64_t t_ns = kEpochNs + i * 173 * kMs;
    const ArmState s = t.at(t_ns), before = t.at(t_ns - h), after = t.at(t_ns + h);
    for (int j = 0; j < 6; ++j) {
      const double numeric = (after.position[j] - before.position[j]) / (2e-9 * h);
      EXPECT_NEAR(numeric, s.velocity[j], 1e-6 + 1e-5 * std::abs(s.velocity[j]));
    }
    const double jaw_numeric = (after.jaw_position_rad - before.jaw_position_rad) / (2e-9 * h);
    EXPECT_NEAR(jaw_numeric, s.jaw_velocity_radps, 1e-6);
  }
}

TEST(SimTrajectory, TwistIsTheDerivativeOfThePose) {
  for (Arm arm : {Arm::PSM3, Arm::ECM}) {
    const ArmTrajectory t(arm, kDefaultSeed);
    const int64_t h = kMs / 10;
    const double dt = 2e-9 * h;
    for (int i = 0; i < 50; ++i) {
      const int64_t t_ns = kEpochNs + i * 311 * kMs;
      const ArmState s = t.at(t_ns), b = t.at(t_ns - h), a = t.at(t_ns + h);
      for (int k = 0; k < 3; ++k) {
        const double numeric = (a.pose.position_m[k] - b.pose.position_m[k]) / dt;
        EXPECT_NEAR(numeric, s.twist.linear_mps[k], 1e-7);
      }
      // omega from q(t+h) * conj(q(t-h)) = rotation by omega * 2h (small angle: 2 * vector part)
      const Quat& qa = a.pose.orientation_xyzw;
      Quat qb = b.pose.orientation_xyzw;
      qb = {-qb[0], -qb[1], -qb[2], qb[3]};
      const Vec3 v{qa[3] * qb[0] + qa[0] * qb[3] + qa[1] * qb[2] - qa[2] * qb[1],
                   qa[3] * qb[1] - qa[0] * qb[2] + qa[1] * qb[3] + qa[2] * qb[0],
                   qa[3] * qb[2] + qa[0] * qb[1] - qa[1] * qb[0] + qa[2] * qb[3]};
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(2.0 * v[k] / dt, s.twist.angular_radps[k], 1e-6);
    }
  }
}

TEST(SimTrajectory, ZeroJointsPutTheTipOnTheShaftAxis) {
  std::array<double, kMaxJoints> q{0, 0, 0.1, 0, 0, 0}, dq{0, 0, 1.0, 0, 0, 0};
  Pose pose;
  Twist twist;
  forwardKinematics(Arm::PSM1, q, dq, &pose, &twist);
  EXPECT_DOUBLE_EQ(pose.position_m[2], 0.1 + kPsmWristToTipM);
  EXPECT_DOUBLE_EQ(pose.position_m[0], 0.0);
  EXPECT_DOUBLE_EQ(twist.linear_mps[2], 1.0);  // insertion moves the tip along z
  EXPECT_DOUBLE_EQ(pose.orientation_xyzw[3], 1.0);
}

TEST(SimTrajectory, StaysInARealisticWorkspaceAndTheJawOpensAndCloses) {
  const ArmTrajectory t(Arm::PSM1, kDefaultSeed);
  double jaw_min = 10, jaw_max = -10, max_speed = 0;
  for (int64_t t_ns = kEpochNs; t_ns < kEpochNs + 60 * kSecond; t_ns += 20 * kMs) {
    const ArmState s = t.at(t_ns);
    const double reach = norm3(s.pose.position_m);
    EXPECT_GT(reach, 0.09);
    EXPECT_LT(reach, 0.15);
    const double quat_norm = std::sqrt(s.pose.orientation_xyzw[0] * s.pose.orientation_xyzw[0] +
                                       s.pose.orientation_xyzw[1] * s.pose.orientation_xyzw[1] +
                                       s.pose.orientation_xyzw[2] * s.pose.orientation_xyzw[2] +
                                       s.pose.orientation_xyzw[3] * s.pose.orientation_xyzw[3]);
    EXPECT_NEAR(quat_norm, 1.0, 1e-12);
    jaw_min = std::min(jaw_min, s.jaw_position_rad);
    jaw_max = std::max(jaw_max, s.jaw_position_rad);
    max_speed = std::max(max_speed, norm3(s.twist.linear_mps));
  }
  EXPECT_GE(jaw_min, 0.05 - 1e-12);
  EXPECT_LE(jaw_max, 0.95 + 1e-12);
  EXPECT_GT(jaw_max - jaw_min, 0.5);  // it really opens and closes within a minute
  EXPECT_GT(max_speed, 0.01);         // the tip moves at surgical speeds (cm/s) ...
  EXPECT_LT(max_speed, 0.5);          // ... not faster
}

TEST(SimTrajectory, ArmTableAndJointNames) {
  EXPECT_EQ(armFromName("PSM3"), Arm::PSM3);
  EXPECT_FALSE(armFromName("PSM4").has_value());
  EXPECT_EQ(jointNames(Arm::ECM).size(), 4u);
  EXPECT_EQ(ArmTrajectory(Arm::ECM, 1).at(0).joint_count, 4);
  EXPECT_EQ(jointNames(Arm::PSM1).size(), 6u);
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
