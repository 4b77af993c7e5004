// The monitor intake's byte ring (common/spsc_byte_ring.hpp).
#include "common/spsc_byte_ring.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <random>
#include <thread>
#include <vector>

namespace hddservo {
namespace {

struct Expected {
  uint32_t tag;
  int64_t stamp;
  std::vector<uint8_t> bytes;
};

// Random sizes 0..300 bytes through a 1 kB ring, interleaved pushes and pops, many wraps: every
// record comes out once, in order, with its tag, stamp and bytes, checked against a plain queue of
// copies.
TEST(SpscByteRing, RecordsComeOutInOrderAndIntactAcrossWraps) {
  SpscByteRing ring(1024);
  std::mt19937 rng(3);
  std::deque<Expected> queue;
  int64_t pushed = 0, popped = 0, refused = 0;
  for (int step = 0; step < 20000; ++step) {
    if (rng() % 2 == 0) {
      Expected e{static_cast<uint32_t>(rng()), static_cast<int64_t>(rng()) << 20,
                 std::vector<uint8_t>(rng() % 301)};
      for (auto& b : e.bytes) b = static_cast<uint8_t>(rng());
      if (ring.try_push(e.tag, e.stamp, e.bytes.data(), static_cast<uint32_t>(e.bytes.size()))) {
        queue.push_back(std::move(e));
        ++pushed;
      } else {
        ++refused;
      }
    } else {
      const bool got = ring.try_pop([&](const SpscByteRing::Record& r) {
        ASSERT_FALSE(queue.empty());
        const Expected& e = queue.front();
        EXPECT_EQ(r.tag, e.tag);
        EXPECT_EQ(r.stamp, e.stamp);
        ASSERT_EQ(r.size, e.bytes.size());
        EXPECT_EQ(std::vector<uint8_t>(r.data, r.data + r.size), e.bytes);
        queue.pop_front();
        ++popped;
      });
      if (!got) {
        EXPECT_TRUE(queue.empty());
      }
    }
  }
  while (ring.try_pop([&](const SpscByteRing::Record&) {
    queue.pop_front();
    ++popped;
  })) {
  }
  EXPECT_TRUE(queue.empty());
  EXPECT_EQ(pushed, popped);
  EXPECT_GT(refused, 0) << "the test should fill the ring at times";
  EXPECT_GT(pushed, 5000);
  EXPECT_EQ(ring.used(), 0u);
}

// Random sizes against an independent model of the buffer: a map of which bytes hold an unread
// record (or a wrap gap before one). A push must be accepted exactly when the bytes it needs are
// free: its header and padded payload from the write position, or, when they would run past the
// end, the rest of the buffer (the wrap gap) and then as many bytes from offset 0. Both what fits
// and what does not are checked.
TEST(SpscByteRing, APushIsAcceptedExactlyWhenTheBytesItNeedsAreFree) {
  constexpr size_t kCapacity = 512;
  SpscByteRing ring(kCapacity);
  std::mt19937 rng(11);
  std::vector<bool> taken(kCapacity, false);
  struct Claim {
    size_t begin, length;  // absolute byte offsets: gap and record together
  };
  std::deque<Claim> claims;
  size_t head = 0;  // absolute write position of the model
  auto mark = [&](size_t begin, size_t length, bool value) {
    for (size_t i = 0; i < length; ++i) taken[(begin + i) % kCapacity] = value;
  };
  auto all_free = [&](size_t begin, size_t length) {
    for (size_t i = 0; i < length; ++i)
      if (taken[(begin + i) % kCapacity]) return false;
    return true;
  };
  int64_t accepted = 0, refused = 0;
  for (int step = 0; step < 20000; ++step) {
    if (rng() % 3 != 0) {
      const uint32_t size = static_cast<uint32_t>(rng() % 260);  // past max_payload (240) at times
      const size_t need = 16 + (size + 15) / 16 * 16;
      const size_t offset = head % kCapacity, to_end = kCapacity - offset;
      const size_t claim = need > to_end ? to_end + need : need;
      // The gap and the record must not overlap each other either (claim <= capacity).
      const bool fits = size <= kCapacity / 2 - 16 && claim <= kCapacity && all_free(head, claim);
      uint8_t payload[260] = {};
      EXPECT_EQ(ring.try_push(static_cast<uint32_t>(step), 0, payload, size), fits)
          << "step " << step << ": size " << size << ", offset " << offset << ", used "
          << ring.used();
      if (fits) {
        mark(head, claim, true);
        claims.push_back({head, claim});
        head += claim;
        ++accepted;
      } else {
        ++refused;
      }
    } else {
      const bool got = ring.try_pop([](const SpscByteRing::Record&) {});
      EXPECT_EQ(got, !claims.empty()) << step;
      if (got && !claims.empty()) {
        mark(claims.front().begin, claims.front().length, false);
        claims.pop_front();
      }
    }
    size_t in_use = 0;
    for (const Claim& c : claims) in_use += c.length;
    ASSERT_EQ(ring.used(), in_use) << step;
  }
  EXPECT_GT(accepted, 5000) << "the test should fill and drain the ring";
  EXPECT_GT(refused, 1000);
}

// Capacity: a record costs a 16-byte header plus its payload padded to 16 bytes, so a 256-byte ring
// takes exactly four 48-byte records; the fifth is refused and never appears; after one pop one
// more fits (at offset 0, no wrap gap). A payload over half the ring is refused outright.
TEST(SpscByteRing, FullRingRefusesAndTheRefusedRecordNeverAppears) {
  SpscByteRing ring(256);
  uint8_t payload[48] = {};
  for (uint32_t i = 0; i < 4; ++i) EXPECT_TRUE(ring.try_push(i, 0, payload, 48)) << i;
  EXPECT_FALSE(ring.try_push(4, 0, payload, 48));
  EXPECT_EQ(ring.used(), 256u);
  uint32_t first = 99;
  EXPECT_TRUE(ring.try_pop([&](const SpscByteRing::Record& r) { first = r.tag; }));
  EXPECT_EQ(first, 0u);
  EXPECT_TRUE(ring.try_push(5, 0, payload, 48));
  std::vector<uint32_t> tags;
  while (ring.try_pop([&](const SpscByteRing::Record& r) { tags.push_back(r.tag); })) {
  }
  EXPECT_EQ(tags, (std::vector<uint32_t>{1, 2, 3, 5}));
  EXPECT_EQ(ring.max_payload(), 112u);
  const uint8_t oversized[113] =
      {};  // as long as the size it claims: a wrongly accepted push reads no further
  EXPECT_FALSE(ring.try_push(6, 0, oversized, 113));
  EXPECT_THROW(SpscByteRing(1000), std::invalid_argument);
}

// Two threads, 300,000 records of 1..200 bytes whose bytes and stamp encode their index, through a
// 4 kB ring: the consumer sees exactly the records the producer could push, in order and intact.
TEST(SpscByteRing, TwoThreadsHandOverEveryPushedRecordIntact) {
  SpscByteRing ring(4096);
  constexpr int kRecords = 300000;
  std::atomic<bool> done{false};
  int64_t pushed = 0;
  std::thread producer([&] {
    uint8_t buf[200];
    for (int i = 0; i < kRecords; ++i) {
      const uint32_t size = 1 + static_cast<uint32_t>(i % 200);
      for (uint32_t b = 0; b < size; ++b) buf[b] = static_cast<uint8_t>(i + b);
      while (!ring.try_push(static_cast<uint32_t>(i), i, buf, size)) std::this_thread::yield();
      ++pushed;
    }
    done.store(true, std::memory_order_release);
  });
  int64_t next = 0, bad = 0;
  while (true) {
    const bool got = ring.try_pop([&](const SpscByteRing::Record& r) {
      if (r.stamp != next || r.tag != static_cast<uint32_t>(next) ||
          r.size != 1 + static_cast<uint32_t>(next % 200))
        ++bad;
      for (uint32_t b = 0; b < r.size; ++b)
        if (r.data[b] != static_cast<uint8_t>(next + b)) ++bad;
      ++next;
    });
    if (!got && done.load(std::memory_order_acquire) && ring.used() == 0) break;
  }
  producer.join();
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(next, kRecords);
  EXPECT_EQ(pushed, kRecords);
}

}  // namespace
}  // namespace hddservo
