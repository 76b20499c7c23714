// A bounded FIFO between the sync thread and the writer pool. push() never blocks: when the queue
// is full the oldest unwritten item is dropped (and counted) so that ROS callbacks and matching
// never wait for the disk. pop() blocks until an item or close().
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

namespace surgsync {
namespace online {

template <typename T>
class PacketQueue {
 public:
  explicit PacketQueue(size_t capacity) : capacity_(capacity) {
    if (capacity == 0) throw std::invalid_argument("queue capacity must be > 0");
  }

  // Returns the item dropped to make room, if any.
  std::optional<T> push(T item) {
    std::optional<T> dropped;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (items_.size() >= capacity_) {
        dropped = std::move(items_.front());
        items_.pop_front();
        ++dropped_count_;
      }
      items_.push_back(std::move(item));
      ++pushed_count_;
    }
    ready_.notify_one();
    return dropped;
  }

  // Blocks until an item is available; empty once closed and drained.
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [this] { return !items_.empty() || closed_; });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  // Wakes every pop(); items already queued are still handed out (drain).
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  size_t capacity() const { return capacity_; }
  uint64_t droppedCount() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_count_;
  }
  uint64_t pushedCount() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pushed_count_;
  }

 private:
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
  bool closed_ = false;
  uint64_t dropped_count_ = 0;
  uint64_t pushed_count_ = 0;
};

}  // namespace online
}  // namespace surgsync
