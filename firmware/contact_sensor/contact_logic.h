// Contact decision for one capacitive channel: threshold with hysteresis.
// Plain C++ without Arduino headers so that the same code runs in the sketch and in the host-side
// gtest (test/gtest/test_contact_logic.cpp). The bridge's serial source applies the same rule
// (src/surgsync/contact.py, HysteresisThreshold); both are checked against
// test/data/contact_hysteresis_cases.json.
#ifndef SURGSYNC_CONTACT_LOGIC_H
#define SURGSYNC_CONTACT_LOGIC_H

namespace contact_logic {

struct Channel {
  long threshold;   // contact starts at reading >= threshold
  long hysteresis;  // contact ends at reading < threshold - hysteresis
  bool contact;     // current decision
};

inline Channel make_channel(long threshold, long hysteresis) {
  Channel channel = {threshold, hysteresis, false};
  return channel;
}

// Feed one reading of capacitiveSensor(); returns the new decision. A negative reading is the
// library's error code (-1 bad pin, -2 timeout): no measurement, so the output drops to "no
// contact" instead of staying stuck at contact.
inline bool update(Channel& channel, long reading) {
  if (reading < 0) {
    channel.contact = false;
  } else if (channel.contact) {
    channel.contact = reading >= channel.threshold - channel.hysteresis;
  } else {
    channel.contact = reading >= channel.threshold;
  }
  return channel.contact;
}

}  // namespace contact_logic

#endif  // SURGSYNC_CONTACT_LOGIC_H
