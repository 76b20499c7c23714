// PacketQueue: bounded, never blocks a producer, drops the oldest unwritten item when full.
#include <gtest/gtest.h>

#include <thread>

#include "surgsync/online/packet_queue.h"

using surgsync::online::PacketQueue;

// pushes:  1 2 3 4 5   capacity 3
// queue:   [3 4 5]     1 and 2 dropped (oldest first), counted
TEST(PacketQueue, OverflowDropsTheOldestUnwritten) {
  PacketQueue<int> queue(3);
  EXPECT_FALSE(queue.push(1));
  EXPECT_FALSE(queue.push(2));
  EXPECT_FALSE(queue.push(3));
  EXPECT_EQ(*queue.push(4), 1);
  EXPECT_EQ(*queue.push(5), 2);
  EXPECT_EQ(queue.droppedCount(), 2u);
  EXPECT_EQ(queue.pushedCount(), 5u);
  EXPECT_EQ(*queue.pop(), 3);
  EXPECT_EQ(*queue.pop(), 4);
  EXPECT_EQ(*queue.pop(), 5);
}

TEST(PacketQueue, CloseDrainsWhatIsQueuedThenEnds) {
  PacketQueue<int> queue(4);
  queue.push(1);
  queue.push(2);
  queue.close();
  EXPECT_EQ(*queue.pop(), 1);
  EXPECT_EQ(*queue.pop(), 2);
  EXPECT_FALSE(queue.pop());
}

TEST(PacketQueue, CloseWakesABlockedConsumer) {
  PacketQueue<int> queue(1);
  std::thread consumer([&queue] { EXPECT_FALSE(queue.pop()); });
  queue.close();
  consumer.join();
}
