#pragma once
// Single-producer single-consumer ring of variable-length byte records, lock-free and wait-free.
//
// The monitor's intake hands messages from the thread that drains the shared-memory queues to the
// thread that decodes and logs them (processes/monitor_main.cpp). The messages differ in size by
// 30x (a 44-byte position, a 1.3 kB truth batch), so a ring of fixed slots would waste most of its
// memory; this one packs records back to back. Layout: a 16-byte header {size, tag, stamp} then the
// payload, padded to 16 bytes. A record that does not fit before the end of the buffer is preceded
// by a wrap marker and starts again at offset 0. The buffer is allocated and touched once, at
// construction; push and pop never allocate or block: try_push fails when the ring is full (the
// caller counts the loss), try_pop when it is empty. Acquire/release on the two byte counters is
// the whole protocol (as SpscRing).
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace hddservo {

class SpscByteRing {
 public:
  struct Record {
    uint32_t tag;         // the producer's label (e.g. a channel index)
    int64_t stamp;        // the producer's time stamp (e.g. a receive time)
    const uint8_t* data;  // valid until try_pop's callback returns
    uint32_t size;        // [bytes]
  };

  // capacity_bytes: a power of two, at least 64.
  explicit SpscByteRing(size_t capacity_bytes) : capacity_(capacity_bytes) {
    if (capacity_bytes < 64 || (capacity_bytes & (capacity_bytes - 1)) != 0)
      throw std::invalid_argument(
          "SpscByteRing: capacity must be a power of two of at least 64 bytes");
    buffer_.reset(new uint8_t[capacity_bytes]);
    std::memset(buffer_.get(), 0, capacity_bytes);  // fault every page in now, not in the loop
  }

  size_t capacity() const noexcept { return capacity_; }
  // The largest payload a record can carry: half the ring (a wrap can cost up to one record's
  // length).
  size_t max_payload() const noexcept { return capacity_ / 2 - kHeader; }
  // Bytes in use now (headers, padding and wrap gaps included).
  size_t used() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

  bool try_push(uint32_t tag, int64_t stamp, const void* data, uint32_t size) noexcept {
    if (size > max_payload()) return false;
    const size_t need = kHeader + padded(size);
    const size_t head = head_.load(std::memory_order_relaxed);
    const size_t free = capacity_ - (head - tail_.load(std::memory_order_acquire));
    const size_t offset = head & (capacity_ - 1);
    const size_t to_end =
        capacity_ - offset;  // a multiple of 16, so a header always fits before the end
    size_t at = head;
    if (need > to_end) {  // wrap: mark the rest of the buffer as unused, start at 0
      if (free < to_end + need) return false;
      write_header(offset, kWrapMarker, 0, 0);
      at += to_end;
    } else if (free < need) {
      return false;
    }
    const size_t o = at & (capacity_ - 1);
    write_header(o, size, tag, stamp);
    if (size > 0) std::memcpy(buffer_.get() + o + kHeader, data, size);
    head_.store(at + need, std::memory_order_release);
    return true;
  }

  // Hands the oldest record to on_record(const Record&) and frees it; false if the ring is empty.
  template <typename OnRecord>
  bool try_pop(OnRecord&& on_record) noexcept(noexcept(on_record(std::declval<const Record&>()))) {
    size_t tail = tail_.load(std::memory_order_relaxed);
    const size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    Header h = read_header(tail & (capacity_ - 1));
    if (h.size == kWrapMarker) {
      tail += capacity_ - (tail & (capacity_ - 1));
      h = read_header(0);
    }
    const size_t o = tail & (capacity_ - 1);
    on_record(Record{h.tag, h.stamp, buffer_.get() + o + kHeader, h.size});
    tail_.store(tail + kHeader + padded(h.size), std::memory_order_release);
    return true;
  }

 private:
  struct Header {
    uint32_t size;
    uint32_t tag;
    int64_t stamp;
  };
  static_assert(sizeof(Header) == 16);
  static constexpr size_t kHeader = sizeof(Header);
  static constexpr uint32_t kWrapMarker = 0xFFFFFFFFu;
  static size_t padded(size_t n) { return (n + 15) & ~size_t{15}; }

  void write_header(size_t offset, uint32_t size, uint32_t tag, int64_t stamp) noexcept {
    const Header h{size, tag, stamp};
    std::memcpy(buffer_.get() + offset, &h, kHeader);
  }
  Header read_header(size_t offset) const noexcept {
    Header h;
    std::memcpy(&h, buffer_.get() + offset, kHeader);
    return h;
  }

  const size_t capacity_;
  std::unique_ptr<uint8_t[]> buffer_;
  alignas(64) std::atomic<size_t> head_{0};  // bytes ever written (wrap gaps included)
  alignas(64) std::atomic<size_t> tail_{0};  // bytes ever freed
};

}  // namespace hddservo
