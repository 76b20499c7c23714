// Prints the C++ ground-truth trajectory for the cross-language pytest
// (test/python/test_sim_trajectory.py, test_skill_profiles.py): usage
// `sim_trajectory_dump SEED [PROFILE OPERATOR_SEED] T_NS...` (PROFILE: an operator profile name,
// e.g. novice); one line per arm and time: ARM T_NS then every ArmState double with 17
// significant digits (exact round trip).
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "surgsync/sim/trajectory.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: sim_trajectory_dump SEED T_NS...\n");
    return 2;
  }
  const uint64_t seed = std::strtoull(argv[1], nullptr, 10);
  int first_time = 2;
  surgsync::sim::OperatorProfile profile;
  if (argc > 3 && std::isalpha(static_cast<unsigned char>(argv[2][0]))) {
    const auto found = surgsync::sim::operatorProfile(argv[2], std::strtoull(argv[3], nullptr, 10));
    if (!found) {
      std::fprintf(stderr, "unknown profile %s\n", argv[2]);
      return 2;
    }
    profile = *found;
    first_time = 4;
  }
  for (const surgsync::sim::ArmSpec& spec : surgsync::sim::armSpecs()) {
    const surgsync::sim::ArmTrajectory trajectory(spec.arm, seed, profile);
    for (int i = first_time; i < argc; ++i) {
      const int64_t t_ns = std::strtoll(argv[i], nullptr, 10);
      const surgsync::sim::ArmState s = trajectory.at(t_ns);
      std::printf("%s %lld", spec.name, static_cast<long long>(t_ns));
      auto put = [](double v) { std::printf(" %.17g", v); };
      for (int j = 0; j < s.joint_count; ++j) put(s.position[j]);
      for (int j = 0; j < s.joint_count; ++j) put(s.velocity[j]);
      for (int j = 0; j < s.joint_count; ++j) put(s.effort[j]);
      for (double v : s.pose.position_m) put(v);
      for (double v : s.pose.orientation_xyzw) put(v);
      for (double v : s.twist.linear_mps) put(v);
      for (double v : s.twist.angular_radps) put(v);
      put(s.jaw_position_rad);
      put(s.jaw_velocity_radps);
      put(s.jaw_effort);
      std::printf("\n");
    }
  }
  return 0;
}
