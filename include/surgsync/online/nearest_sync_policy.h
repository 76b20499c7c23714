// The online matching policy: a plain object with no ROS (message_filters style, N streams chosen at
// run time). Stream 0 is the reference (the left image): every reference sample asks, for every
// other stream, for the sample closest to it in header stamp.
//
//   nearest streams: look before and after the reference; the decision waits until a sample
//                    stamped past reference + tolerance (outside the matching window) has
//                    arrived, or until `now` has passed reference + tolerance + arrival_wait
//                    (nothing closer can still come), whichever is first. Waiting past the window,
//                    not just for any sample after the reference, lets a closer sample that
//                    arrives out of order (after a later one) still win.
//   held streams:    (contact) the latest sample stamped at or before the reference, if it is no
//                    older than the stream's tolerance (its maximum age).
//
// A reference is admitted when every required stream has a sample within its tolerance; optional
// streams that have none are absent from the packet. Rejections are counted per stream and cause.
// Bad stamps are counted per stream and never buffered: zero stamps (invalid dVRK data), a stamp
// already buffered (a re-sent sample), and a stamp further ahead of its arrival time than
// max_stamp_lead (a clock jump). A sample older than the newest of its stream is buffered in
// order (it may be the nearest) and counted as out of order. References are decided in stamp
// order, so the admitted packets come out in increasing reference stamp.
//
// A sample stamped ahead of its stream's usual lead (stamp - arrival, median of the last few
// samples) by more than the stream's tolerance, yet under max_stamp_lead, is buffered (it may be
// the nearest to some reference) but counted as `ahead` and never taken as the sign that a window
// has closed: otherwise one such sample would decide every reference it is ahead of before their
// real samples arrive, and drop them all as too early.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace surgsync {
namespace online {

enum class StreamMode { kNearest, kHeld };

// Why a stream had no usable sample for a reference.
enum class MissCause { kMissing, kTooEarly, kTooLate };
constexpr int kMissCauseCount = 3;
inline const char* missCauseName(MissCause cause) {
  switch (cause) {
    case MissCause::kMissing: return "missing";
    case MissCause::kTooEarly: return "too_early";
    case MissCause::kTooLate: return "too_late";
  }
  return "?";
}

struct SyncStreamOptions {
  std::string name;
  bool required = true;
  StreamMode mode = StreamMode::kNearest;
  int64_t tolerance_ns = 10000000;  // nearest: max |stamp - reference|; held: max age
};

struct SyncStreamStats {
  uint64_t added = 0;
  uint64_t zero_stamps = 0;                       // rejected on arrival
  uint64_t duplicate_stamps = 0;                  // stamp already received: rejected on arrival
  uint64_t out_of_order = 0;                      // older than the stream's newest: buffered
  uint64_t stamp_jumps = 0;                       // too far ahead of arrival: rejected
  uint64_t ahead = 0;                             // ahead of the stream's usual lead: buffered,
                                                  // no evidence that a window closed
  uint64_t evicted = 0;                           // pushed out by the time-span bound (on the
                                                  // reference stream: undecided references)
  uint64_t misses[kMissCauseCount] = {0, 0, 0};   // required: the reference was dropped
                                                  // optional: the stream was absent
  uint64_t misses_total() const { return misses[0] + misses[1] + misses[2]; }
};

struct SyncStats {
  uint64_t references = 0;              // non-zero reference samples received
  uint64_t admitted = 0;
  uint64_t dropped = 0;                 // references some required stream failed (counted once)
  uint64_t out_of_order_references = 0; // older than an already decided reference: discarded
  uint64_t after_cutoff = 0;            // references after the stop cut-off: discarded
  uint64_t before_start = 0;            // references older than the first sample of some
                                        // required stream (it was not connected yet, so its
                                        // nearest sample may never have been received)
  std::vector<SyncStreamStats> streams;
};

template <typename Payload>
class NearestSyncPolicy {
 public:
  struct Entry {
    int64_t stamp_ns = 0;
    Payload payload{};
    bool on_time = true;  // false: stamped ahead of the stream's usual lead (see above)
  };
  // samples[s] is stream s's chosen entry (samples[0] the reference); empty for an absent
  // optional stream.
  struct Match {
    int64_t reference_ns = 0;
    std::vector<std::optional<Entry>> samples;
  };

  // buffer_span_ns bounds each buffer by time (a 1 kHz stream needs about a second);
  // arrival_wait_ns is how long past reference + tolerance a sample may still be in transit;
  // max_stamp_lead_ns is how far a stamp may be ahead of its receive time (clock offset between
  // machines) before the sample is a clock jump.
  NearestSyncPolicy(std::vector<SyncStreamOptions> streams, int64_t buffer_span_ns,
                    int64_t arrival_wait_ns,
                    int64_t max_stamp_lead_ns = std::numeric_limits<int64_t>::max())
      : options_(std::move(streams)),
        buffers_(options_.size()),
        first_stamp_ns_(options_.size(), 0),
        leads_(options_.size()),
        newest_stamp_ns_(options_.size(), 0),
        buffer_span_ns_(buffer_span_ns),
        arrival_wait_ns_(arrival_wait_ns),
        max_stamp_lead_ns_(max_stamp_lead_ns) {
    if (options_.size() < 1) throw std::invalid_argument("the policy needs a reference stream");
    if (buffer_span_ns <= 0) throw std::invalid_argument("buffer span must be > 0");
    if (arrival_wait_ns < 0) throw std::invalid_argument("arrival wait must be >= 0");
    if (max_stamp_lead_ns <= 0) throw std::invalid_argument("max stamp lead must be > 0");
    for (const auto& o : options_) {
      if (o.tolerance_ns <= 0) {
        throw std::invalid_argument("tolerance of stream " + o.name + " must be > 0");
      }
    }
    stats_.streams.resize(options_.size());
  }

  size_t streamCount() const { return options_.size(); }
  const SyncStreamOptions& options(size_t stream) const { return options_.at(stream); }
  const SyncStats& stats() const { return stats_; }
  size_t buffered(size_t stream) const { return buffers_.at(stream).size(); }
  size_t pendingReferences() const { return buffers_[0].size(); }

  // Whether the sample of `stream` stamped `stamp_ns`, just added, can let process() decide
  // something before the next deadline: a reference, or a sample past the oldest pending
  // reference's window on its stream. Any other sample only waits in its buffer, so a caller may
  // skip process() for it (24 kinematic topics at 1 kHz would otherwise wake the matching thread
  // 24,000 times a second for the few samples that close a window); deadlines need its own tick.
  bool mayDecide(size_t stream, int64_t stamp_ns) const {
    if (stream == 0) return true;
    if (buffers_[0].empty()) return false;
    return stamp_ns > windowEndNs(stream, buffers_[0].front().stamp_ns);
  }

  // Adds one sample (any arrival order) received at `receive_ns` (0: unknown, no clock-jump
  // check). Returns false when it is rejected: zero stamp, duplicate stamp, clock jump, a
  // reference not newer than the last decided one, or a reference after the cut-off.
  bool add(size_t stream, int64_t stamp_ns, Payload payload, int64_t receive_ns = 0) {
    SyncStreamStats& st = stats_.streams.at(stream);
    if (stamp_ns == 0) {
      ++st.zero_stamps;
      return false;
    }
    if (receive_ns != 0 && stamp_ns - receive_ns > max_stamp_lead_ns_) {
      ++st.stamp_jumps;
      return false;
    }
    std::deque<Entry>& buffer = buffers_[stream];
    const auto at = std::upper_bound(buffer.begin(), buffer.end(), stamp_ns,
                                     [](int64_t t, const Entry& e) { return t < e.stamp_ns; });
    if (stamp_ns == newest_stamp_ns_[stream] ||
        (at != buffer.begin() && (at - 1)->stamp_ns == stamp_ns)) {
      ++st.duplicate_stamps;  // the first copy stays
      return false;
    }
    const bool on_time = isOnTime(stream, stamp_ns, receive_ns);
    if (!on_time) {
      ++st.ahead;
    } else {
      // Only on-time samples move the stream's newest stamp: the real samples that follow one
      // stamped ahead are not out of order.
      if (stamp_ns < newest_stamp_ns_[stream]) ++st.out_of_order;
      newest_stamp_ns_[stream] = std::max(newest_stamp_ns_[stream], stamp_ns);
    }
    if (stream == 0) {
      if (decided_any_ && stamp_ns <= last_reference_ns_) {
        ++stats_.out_of_order_references;
        return false;
      }
      if (stamp_ns > cutoff_ns_) {
        ++stats_.after_cutoff;
        return false;
      }
      ++stats_.references;
    }
    ++st.added;
    if (first_stamp_ns_[stream] == 0 || stamp_ns < first_stamp_ns_[stream]) {
      first_stamp_ns_[stream] = stamp_ns;
    }
    buffer.insert(at, Entry{stamp_ns, std::move(payload), on_time});  // sorted, any arrival order
    enforceSpan(stream);
    return true;
  }

  // Decides every pending reference that can be decided at time `now_ns` (same clock as the
  // stamps) and returns the admitted ones, oldest first.
  std::vector<Match> process(int64_t now_ns) { return decide(now_ns, /*force=*/false, 0); }

  // At stop, step 1: references stamped after `cutoff_ns` are discarded from now on (counted);
  // the earlier ones are still decided normally while their samples arrive.
  void setCutoff(int64_t cutoff_ns) {
    cutoff_ns_ = cutoff_ns;
    while (!buffers_[0].empty() && buffers_[0].back().stamp_ns > cutoff_ns) {
      buffers_[0].pop_back();
      ++stats_.after_cutoff;
    }
  }
  // References at or before the cut-off still waiting for a decision.
  size_t pendingBeforeCutoff() const { return buffers_[0].size(); }

  // At stop, step 2: decides every remaining reference with what has arrived.
  std::vector<Match> flush(int64_t cutoff_ns) {
    setCutoff(cutoff_ns);
    return decide(0, /*force=*/true, cutoff_ns);
  }

 private:
  enum class Outcome { kWait, kFound, kMiss };
  struct Choice {
    Outcome outcome = Outcome::kWait;
    MissCause cause = MissCause::kMissing;
    size_t index = 0;
  };

  // The stamp past which a sample of `stream` shows that nothing closer to `ref_ns` can come.
  // Held: any later sample ends the state sought. Nearest: a sample past the window (the buffer
  // is sorted, so the newest one tells).
  int64_t windowEndNs(size_t stream, int64_t ref_ns) const {
    const SyncStreamOptions& o = options_[stream];
    return o.mode == StreamMode::kHeld ? ref_ns : ref_ns + o.tolerance_ns;
  }

  Choice choose(size_t stream, int64_t ref_ns, int64_t now_ns, bool force) const {
    const SyncStreamOptions& o = options_[stream];
    const std::deque<Entry>& buffer = buffers_[stream];
    Choice c;
    // First entry stamped after the reference.
    const auto after = std::upper_bound(buffer.begin(), buffer.end(), ref_ns,
                                        [](int64_t t, const Entry& e) { return t < e.stamp_ns; });
    const bool have_after = after != buffer.end();
    const bool have_before = after != buffer.begin();
    const bool held = o.mode == StreamMode::kHeld;
    const int64_t window_end_ns = windowEndNs(stream, ref_ns);
    const bool seen_past_window = onTimePastWindow(buffer, window_end_ns);
    const bool deadline_passed = now_ns >= window_end_ns + arrival_wait_ns_;
    if (!seen_past_window && !force && !deadline_passed) return c;  // kWait
    if (held) {
      if (!have_before) {
        c.outcome = Outcome::kMiss;
        c.cause = have_after ? MissCause::kTooLate : MissCause::kMissing;
        return c;
      }
      const auto before = after - 1;
      if (ref_ns - before->stamp_ns > o.tolerance_ns) {
        c.outcome = Outcome::kMiss;
        c.cause = MissCause::kTooEarly;
        return c;
      }
      c.outcome = Outcome::kFound;
      c.index = static_cast<size_t>(before - buffer.begin());
      return c;
    }
    if (buffer.empty()) {
      c.outcome = Outcome::kMiss;
      c.cause = MissCause::kMissing;
      return c;
    }
    // Closest of the last before and the first after; a tie goes to the earlier sample.
    auto best = after;
    if (!have_after || (have_before && ref_ns - (after - 1)->stamp_ns <= after->stamp_ns - ref_ns)) {
      best = after - 1;
    }
    const int64_t delta_ns = best->stamp_ns - ref_ns;
    if (delta_ns < -o.tolerance_ns) {
      c.outcome = Outcome::kMiss;
      c.cause = MissCause::kTooEarly;
    } else if (delta_ns > o.tolerance_ns) {
      c.outcome = Outcome::kMiss;
      c.cause = MissCause::kTooLate;
    } else {
      c.outcome = Outcome::kFound;
      c.index = static_cast<size_t>(best - buffer.begin());
    }
    return c;
  }

  std::vector<Match> decide(int64_t now_ns, bool force, int64_t cutoff_ns) {
    std::vector<Match> out;
    std::vector<Choice> choices(options_.size());
    while (!buffers_[0].empty()) {
      const int64_t ref_ns = buffers_[0].front().stamp_ns;
      if (force && ref_ns > cutoff_ns) break;
      // A required stream whose first sample came after this reference started (connected)
      // later: samples near the reference may have been published before we listened.
      bool started_late = false;
      for (size_t s = 1; s < options_.size(); ++s) {
        started_late |= options_[s].required && options_[s].mode == StreamMode::kNearest &&
                        first_stamp_ns_[s] != 0 && first_stamp_ns_[s] > ref_ns;
      }
      if (started_late) {
        ++stats_.before_start;
        buffers_[0].pop_front();
        continue;
      }
      bool wait = false;
      for (size_t s = 1; s < options_.size() && !wait; ++s) {
        choices[s] = choose(s, ref_ns, now_ns, force);
        wait = choices[s].outcome == Outcome::kWait;
      }
      if (wait) break;
      bool admitted = true;
      for (size_t s = 1; s < options_.size(); ++s) {
        if (choices[s].outcome != Outcome::kMiss) continue;
        ++stats_.streams[s].misses[static_cast<int>(choices[s].cause)];
        if (options_[s].required) admitted = false;
      }
      if (admitted) {
        Match match;
        match.reference_ns = ref_ns;
        match.samples.resize(options_.size());
        match.samples[0] = std::move(buffers_[0].front());
        for (size_t s = 1; s < options_.size(); ++s) {
          if (choices[s].outcome == Outcome::kFound) match.samples[s] = buffers_[s][choices[s].index];
        }
        out.push_back(std::move(match));
        ++stats_.admitted;
      } else {
        ++stats_.dropped;
      }
      buffers_[0].pop_front();
      decided_any_ = true;
      last_reference_ns_ = ref_ns;
      trimDecided(ref_ns);
    }
    return out;
  }

  // Whether an on-time sample stamped past `window_end_ns` has arrived. The buffer is sorted, so
  // the scan from the newest end stops at the first on-time sample (samples stamped ahead are rare).
  static bool onTimePastWindow(const std::deque<Entry>& buffer, int64_t window_end_ns) {
    for (auto it = buffer.rbegin(); it != buffer.rend() && it->stamp_ns > window_end_ns; ++it) {
      if (it->on_time) return true;
    }
    return false;
  }

  // Records the sample's lead (stamp - arrival) and says whether it is within the stream's
  // tolerance of the median of the last kLeadHistory leads. Unknown arrival times, and the first
  // samples of a stream (no history yet), are on time.
  bool isOnTime(size_t stream, int64_t stamp_ns, int64_t receive_ns) {
    if (receive_ns == 0) return true;
    LeadHistory& h = leads_[stream];
    const int64_t lead_ns = stamp_ns - receive_ns;
    bool on_time = true;
    if (h.count >= kLeadMinHistory) {
      std::array<int64_t, kLeadHistory> sorted{};
      const size_t n = std::min(h.count, kLeadHistory);
      std::copy(h.values.begin(), h.values.begin() + n, sorted.begin());
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.begin() + n);
      on_time = lead_ns - sorted[n / 2] <= options_[stream].tolerance_ns;
    }
    // Every lead enters the history: one sample ahead barely moves the median, while a lasting
    // clock step becomes the new usual lead after half the history.
    h.values[h.next] = lead_ns;
    h.next = (h.next + 1) % kLeadHistory;
    ++h.count;
    return on_time;
  }

  // After deciding `ref_ns`: samples older than ref - tolerance can serve no later reference.
  // The newest of them is kept (a held stream's state, and the "too early" diagnosis).
  void trimDecided(int64_t ref_ns) {
    for (size_t s = 1; s < options_.size(); ++s) {
      std::deque<Entry>& buffer = buffers_[s];
      const int64_t bound = ref_ns - options_[s].tolerance_ns;
      while (buffer.size() > 1 && buffer[1].stamp_ns < bound) buffer.pop_front();
    }
  }

  // The time-span bound: applies even when no reference arrives (camera stalled); on the
  // reference stream it only bites when decisions stall for longer than the span.
  void enforceSpan(size_t stream) {
    std::deque<Entry>& buffer = buffers_[stream];
    const int64_t newest = buffer.back().stamp_ns;
    while (buffer.size() > 1 && newest - buffer.front().stamp_ns > buffer_span_ns_) {
      buffer.pop_front();
      ++stats_.streams[stream].evicted;
    }
  }

  std::vector<SyncStreamOptions> options_;
  std::vector<std::deque<Entry>> buffers_;
  static constexpr size_t kLeadHistory = 15;   // leads kept per stream for the median
  static constexpr size_t kLeadMinHistory = 5;  // fewer: every sample is on time
  struct LeadHistory {
    std::array<int64_t, kLeadHistory> values{};
    size_t next = 0;
    size_t count = 0;
  };

  std::vector<int64_t> first_stamp_ns_;  // earliest stamp received per stream (0: none yet)
  std::vector<LeadHistory> leads_;       // recent stamp - arrival per stream
  std::vector<int64_t> newest_stamp_ns_;  // newest stamp accepted per stream (0: none yet)
  int64_t buffer_span_ns_;
  int64_t arrival_wait_ns_;
  int64_t max_stamp_lead_ns_;
  bool decided_any_ = false;
  int64_t cutoff_ns_ = std::numeric_limits<int64_t>::max();
  int64_t last_reference_ns_ = 0;
  SyncStats stats_;
};

}  // namespace online
}  // namespace surgsync
