#include "surgsync/online/clip_frame.h"

#include <cmath>

#include "surgsync/recorder/time_units.h"

namespace surgsync {
namespace online {

using recorder::ArmBlock;
using recorder::JointStateData;
using recorder::KinematicSample;
using recorder::PoseData;
using recorder::SampleKind;
using recorder::StreamSpec;
using recorder::TwistData;
using nlohmann::json;

namespace {

template <typename Values>
json finiteList(const Values& values, NonFiniteCounter* non_finite) {
  json out = json::array();
  for (double v : values) {
    if (!std::isfinite(v)) {
      ++non_finite->count;
      v = 0.0;
    }
    out.push_back(v);
  }
  return out;
}

const KinematicSample* kinematicOf(const Packet& packet, const StreamSpec& spec) {
  const auto& sample = packet.samples.at(spec.index);
  return sample ? std::get_if<KinematicSample>(&*sample) : nullptr;
}

json jointJson(const JointStateData& js, NonFiniteCounter* nf) {
  return {{"position", finiteList(js.position, nf)},
          {"velocity", finiteList(js.velocity, nf)},
          {"effort", finiteList(js.effort, nf)}};
}

json poseJson(const PoseData& pose, NonFiniteCounter* nf) {
  return {{"position", finiteList(pose.position, nf)},
          {"orientation", finiteList(pose.orientation, nf)}};
}

json twistJson(const TwistData& twist, NonFiniteCounter* nf) {
  return {{"linear", finiteList(twist.linear, nf)}, {"angular", finiteList(twist.angular, nf)}};
}

}  // namespace

json kinematicJson(const std::string& arm, const std::vector<StreamSpec>& streams,
                   const Packet& packet, NonFiniteCounter* nf) {
  json arm_block = {{"measured_data", json::object()}, {"setpoint_data", json::object()}};
  json jaw_block = json::object();
  const TwistData* measured_twist = nullptr;
  for (const StreamSpec& spec : streams) {
    if (spec.arm != arm || !spec.arm_row) continue;
    const KinematicSample* sample = kinematicOf(packet, spec);
    if (!sample) continue;
    json value;
    if (const auto* js = std::get_if<JointStateData>(&sample->data)) {
      // The jaw block holds only the (single) position.
      value = spec.arm_row->block == ArmBlock::kJaw
                  ? json{{"position", finiteList(js->position, nf)}}
                  : jointJson(*js, nf);
    } else if (const auto* pose = std::get_if<PoseData>(&sample->data)) {
      value = poseJson(*pose, nf);
    } else if (const auto* twist = std::get_if<TwistData>(&sample->data)) {
      value = twistJson(*twist, nf);
      if (spec.arm_row->block == ArmBlock::kMeasured) measured_twist = twist;
    }
    if (spec.arm_row->block == ArmBlock::kJaw) {
      jaw_block[spec.arm_row->json_key] = value;
    } else {
      arm_block[recorder::armBlockName(spec.arm_row->block)][spec.arm_row->json_key] = value;
    }
  }
  // measured_cp.velocity is the measured_cv twist, linear first.
  json& measured = arm_block["measured_data"];
  if (measured_twist && measured.contains("measured_cp")) {
    json velocity = finiteList(measured_twist->linear, nf);
    for (double v : finiteList(measured_twist->angular, nf)) velocity.push_back(v);
    measured["measured_cp"]["velocity"] = velocity;
  }
  json record = {{"arm", arm_block}};
  if (recorder::isPsm(arm)) {
    record["jaw"] = jaw_block;
    const auto rate = packet.measured_frequency_hz.find(arm);
    if (rate != packet.measured_frequency_hz.end() && std::isfinite(rate->second)) {
      record["measured_frequency"] = rate->second;
    }
  }
  return json::array({record});
}

json timeSynJson(const std::vector<StreamSpec>& streams, const Packet& packet) {
  json out = json::object();
  json kinematics = json::object();
  json contact_stamps = json::object();
  json receive_ns = json::object();
  json header_stamps = json::object();
  json latency_ms = json::object();
  for (const StreamSpec& spec : streams) {
    const auto& sample = packet.samples.at(spec.index);
    if (!sample) continue;
    const int64_t stamp_ns = recorder::stampOf(*sample);
    receive_ns[spec.id] = recorder::receiveTimeOf(*sample);
    if (spec.camera_row) {
      // Image stamps are capture times (header - latency); the header stamps stay beside them.
      out[spec.camera_row->stamp_key] = stampJson(stamp_ns);
      if (const auto* image = std::get_if<recorder::ImageFrame>(&*sample)) {
        header_stamps[spec.id] = stampJson(stamp_ns + image->latency_ns);
        latency_ms[spec.id] = recorder::nsToMs(image->latency_ns);
      }
    } else if (spec.arm_row) {
      kinematics[spec.arm][recorder::armBlockName(spec.arm_row->block)][spec.arm_row->stamp_key] =
          stampJson(stamp_ns);
    } else if (spec.kind == SampleKind::kContact) {
      contact_stamps[spec.arm] = stampJson(stamp_ns);
    }
  }
  out["Kinematics_set_1"] = kinematics;
  out["contact_stamps"] = contact_stamps;
  out["receive_ns"] = receive_ns;
  out["image_header_stamps"] = header_stamps;
  out["camera_latency_ms"] = latency_ms;
  return out;
}

json contactJson(const std::vector<StreamSpec>& streams, const Packet& packet) {
  json out = {{"PSM1", 0}, {"PSM2", 0}};
  for (const StreamSpec& spec : streams) {
    if (spec.kind != SampleKind::kContact) continue;
    const auto& sample = packet.samples.at(spec.index);
    const auto* contact = sample ? std::get_if<recorder::ContactSample>(&*sample) : nullptr;
    out[spec.arm] = contact && contact->in_contact ? 1 : 0;
  }
  return out;
}

json nullPhaseJson() { return {{"phase", nullptr}}; }
json nullStepJson() { return {{"step", nullptr}}; }

}  // namespace online
}  // namespace surgsync
