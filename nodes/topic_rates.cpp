// topic_rates: measures the rate of topics of any type for a few seconds, by arrivals and by
// header stamps, prints a table and optionally writes JSON. Used by `make demo` and benchmarks:
//   rosrun surgsync topic_rates _duration_s:=5 _topics:="/PSM1/measured_js /side/image_raw"
// Parameters (config/sim.yaml, topic_rates:): duration_s, settle_s, topics ("" = every advertised
// topic but /rosout*), json (output file, "" = none). Exit 1 when there is nothing to measure.
#include <algorithm>
#include <atomic>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>

#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <topic_tools/shape_shifter.h>

#include "surgsync/dvrk/interface.h"
#include "surgsync/sim/header_stamp.h"
#include "surgsync/sim/param_helpers.h"
#include "surgsync/sim/sim_clock.h"
#include "surgsync/sim/topic_rate.h"

namespace {

struct Measured {
  std::string type;
  surgsync::sim::TopicRateMeter meter;
  ros::Subscriber subscriber;
};

std::string formatRate(const std::optional<double>& hz) {
  if (!hz) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", *hz);
  return text;
}


using Topics = std::map<std::string, std::unique_ptr<Measured>>;

// Subscribes to every wanted (or, with none named, every advertised but /rosout*) topic that
// appears during the settle time; the meters only count while `measuring`.
Topics discoverTopics(ros::NodeHandle& nh, const std::vector<std::string>& wanted, double settle_s,
                      std::atomic<bool>& measuring, std::mutex& mutex) {
  Topics topics;
  const ros::WallTime settle_end = ros::WallTime::now() + ros::WallDuration(settle_s);
  do {
    ros::master::V_TopicInfo advertised;
    ros::master::getTopics(advertised);
    for (const ros::master::TopicInfo& info : advertised) {
      const bool all = wanted.empty() && info.name.rfind("/rosout", 0) != 0;
      const bool named = std::find(wanted.begin(), wanted.end(), info.name) != wanted.end();
      if ((!all && !named) || topics.count(info.name)) continue;
      auto measured = std::make_unique<Measured>();
      measured->type = info.datatype;
      Measured* target = measured.get();
      const bool heavy = info.datatype == "sensor_msgs/Image";
      measured->subscriber = nh.subscribe<topic_tools::ShapeShifter>(
          info.name, heavy ? 5 : 2000,
          [target, &measuring, &mutex](const topic_tools::ShapeShifter::ConstPtr& msg) {
            if (!measuring) return;
            const std::optional<int64_t> stamp = surgsync::sim::headerStampNs(*msg);
            std::lock_guard<std::mutex> lock(mutex);
            target->meter.add(surgsync::sim::nowNs(), stamp);
          },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      topics[info.name] = std::move(measured);
    }
    ros::WallDuration(0.2).sleep();
  } while (ros::ok() && ros::WallTime::now() < settle_end);
  return topics;
}

// Prints the table and returns the JSON report (topic -> rates).
nlohmann::json report(const Topics& topics, double duration_s) {
  nlohmann::json out = nlohmann::json::object();
  std::printf("%-34s %-28s %9s %11s %10s %12s\n", "topic", "type", "messages", "arrival_hz",
              "stamp_hz", "max_gap_ms");
  for (const auto& [name, measured] : topics) {
    const surgsync::sim::TopicRateMeter& m = measured->meter;
    std::printf("%-34s %-28s %9lld %11s %10s %12.1f\n", name.c_str(), measured->type.c_str(),
                static_cast<long long>(m.count()), formatRate(m.arrivalRateHz()).c_str(),
                formatRate(m.stampRateHz()).c_str(), m.maxArrivalGapNs() * 1e-6);
    if (m.count() == 0) ROS_WARN("topic_rates: %s received nothing in %.1f s", name.c_str(), duration_s);
    nlohmann::json entry{{"type", measured->type}, {"messages", m.count()},
                         {"zero_stamps", m.zeroStamps()}, {"max_gap_ms", m.maxArrivalGapNs() * 1e-6},
                         {"duration_s", duration_s}};
    entry["arrival_hz"] = m.arrivalRateHz() ? nlohmann::json(*m.arrivalRateHz()) : nlohmann::json();
    entry["stamp_hz"] = m.stampRateHz() ? nlohmann::json(*m.stampRateHz()) : nlohmann::json();
    out[name] = entry;
  }
  std::fflush(stdout);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using surgsync::sim::readParam;
  ros::init(argc, argv, "topic_rates", ros::init_options::AnonymousName);
  ros::NodeHandle nh, pnh("~");
  const double duration_s = readParam<double>(pnh, "duration_s", 5.0);
  const double settle_s = readParam<double>(pnh, "settle_s", 1.0);
  const std::vector<std::string> wanted = surgsync::dvrk::splitList(readParam<std::string>(pnh, "topics", ""));
  const std::string json_path = readParam<std::string>(pnh, "json", "");
  if (!(duration_s > 0)) {
    ROS_FATAL("~duration_s must be > 0");
    return 1;
  }

  ros::AsyncSpinner spinner(2);  // two callbacks at once: full-size frames take a while
  spinner.start();
  std::mutex mutex;
  std::atomic<bool> measuring{false};
  // Topics may still be appearing: discover them during the settle time.
  const Topics topics = discoverTopics(nh, wanted, settle_s, measuring, mutex);
  for (const std::string& name : wanted) {
    if (!topics.count(name)) ROS_WARN("topic_rates: %s is not advertised", name.c_str());
  }
  if (topics.empty()) {
    ROS_FATAL("topic_rates: no topic to measure (is the master at %s running anything?)",
              ros::master::getURI().c_str());
    return 1;
  }
  measuring = true;
  ros::WallDuration(duration_s).sleep();
  measuring = false;
  spinner.stop();

  std::lock_guard<std::mutex> lock(mutex);
  const nlohmann::json rates = report(topics, duration_s);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << rates.dump(2) << "\n";
    if (!out) {
      ROS_FATAL("topic_rates: cannot write %s", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
