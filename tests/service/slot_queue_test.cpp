#include "pfsd/daemon/slot_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace pfsd {
namespace {

TEST(SlotQueue, DeliversInOrderAndReusesSlots) {
  SlotQueue<int> q(3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(q.produce([i](int& s) {
      s = i;
      return true;
    }));
  }
  for (int i = 0; i < 3; ++i) {
    int* s = q.take();
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(*s, i);
    q.release(s);
  }
  EXPECT_EQ(q.take(), nullptr);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(SlotQueue, WhenFullTheOldestIsDroppedAndCounted) {
  SlotQueue<int> q(2);
  for (int i = 0; i < 5; ++i) {
    q.produce([i](int& s) {
      s = i;
      return true;
    });
  }
  EXPECT_EQ(q.dropped(), 3u);
  int* a = q.take();
  int* b = q.take();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, 3);  // the newest two survive
  EXPECT_EQ(*b, 4);
}

TEST(SlotQueue, ARejectedFillReturnsTheSlot) {
  SlotQueue<int> q(1);
  EXPECT_FALSE(q.produce([](int&) { return false; }));
  EXPECT_EQ(q.take(), nullptr);
  EXPECT_TRUE(q.produce([](int& s) {
    s = 9;
    return true;
  }));
  EXPECT_EQ(*q.take(), 9);
}

TEST(SlotQueue, ConcurrentProducersLoseNothingWhileTheConsumerKeepsUp) {
  SlotQueue<int> q(64);
  std::atomic<int> consumed{0};
  std::atomic<bool> done{false};
  std::thread consumer([&] {
    while (!done.load() || q.queued() > 0) {
      if (int* s = q.take()) {
        consumed.fetch_add(1);
        q.release(s);
      } else {
        std::this_thread::yield();
      }
    }
  });
  std::vector<std::thread> producers;
  for (int p = 0; p < 3; ++p) {
    producers.emplace_back([&] {
      for (int i = 0; i < 2000; ++i) {
        q.produce([i](int& s) {
          s = i;
          return true;
        });
        if (i % 16 == 0) std::this_thread::yield();
      }
    });
  }
  for (auto& t : producers) t.join();
  done.store(true);
  consumer.join();
  EXPECT_EQ(consumed.load() + static_cast<int>(q.dropped()), 6000);
}

}  // namespace
}  // namespace pfsd
