// Prints the recorders' stream table for a selection as JSON: the meta/streams.json manifest the
// raw logger would write, plus the known arms. No ROS master needed. Used by bag_to_raw.py so that
// topics are chosen by the one table (src/recorder/stream_table.cpp), never by a Python copy.
//
//   stream_table [--arms PSM1,PSM2,ECM] [--camera-ns /endoscope] [--mono] [--side-camera]
//                [--side-ns /side] [--image-transport raw|compressed]
//                [--side-image-transport raw|compressed] [--contact-arms PSM1,PSM2] [--codec mjpeg]
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surgsync/offline/raw_logger.h"
#include "surgsync/recorder/stream_table.h"

namespace {

namespace rec = surgsync::recorder;

int fail(const std::string& message) {
  std::cerr << "stream_table: " << message << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  rec::StreamSelection selection;
  std::string codec = "mjpeg";
  std::string side_transport;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--mono") {
      selection.mono = true;
      continue;
    }
    if (flag == "--side-camera") {
      selection.side_camera = true;
      continue;
    }
    if (i + 1 >= argc) return fail("option " + flag + " needs a value (or is unknown)");
    const std::string value = argv[++i];
    if (flag == "--arms") {
      selection.arms = surgsync::dvrk::splitList(value);
    } else if (flag == "--contact-arms") {
      selection.contact_arms = surgsync::dvrk::splitList(value);
    } else if (flag == "--camera-ns") {
      selection.camera_ns = value;
    } else if (flag == "--side-ns") {
      selection.side_ns = value;
    } else if (flag == "--image-transport") {
      if (!rec::parseImageTransport(value, &selection.image_transport)) {
        return fail("--image-transport must be raw or compressed, got '" + value + "'");
      }
    } else if (flag == "--side-image-transport") {
      side_transport = value;
    } else if (flag == "--codec") {
      codec = value;
    } else {
      return fail("unknown option " + flag);
    }
  }
  // As the recorders: the side camera follows image_transport unless told otherwise.
  selection.side_image_transport = selection.image_transport;
  if (!side_transport.empty() && !rec::parseImageTransport(side_transport, &selection.side_image_transport)) {
    return fail("--side-image-transport must be raw or compressed, got '" + side_transport + "'");
  }
  for (const std::string& arm : selection.arms) {
    if (!rec::isKnownArm(arm)) return fail("unknown arm '" + arm + "'");
  }
  for (const std::string& arm : selection.contact_arms) {
    if (!rec::isPsm(arm)) return fail("contact arm '" + arm + "' is not a PSM");
  }
  nlohmann::json streams = nlohmann::json::array();
  for (const rec::StreamSpec& spec : rec::buildStreams(selection)) {
    streams.push_back(surgsync::offline::streamManifestEntry(spec, codec));
  }
  std::cout << nlohmann::json{{"format_version", 1}, {"known_arms", rec::knownArms()}, {"streams", streams}}.dump(2)
            << "\n";
  return 0;
}
