#include "transport/lcm_log_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace hddservo::transport {
namespace {

uint64_t be(const uint8_t* p, int bytes) noexcept {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

LcmLogReader::LcmLogReader(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw std::runtime_error(path + ": cannot read the LCM log (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error(path + ": cannot read the LCM log (" + std::strerror(err) + ")");
  }
  size_ = static_cast<size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error(path + ": cannot map the LCM log (" + std::strerror(err) + ")");
    }
    (void)::madvise(p, size_, MADV_SEQUENTIAL);
    bytes_ = static_cast<const uint8_t*>(p);
    mapped_ = true;
  }
  ::close(fd);
}

LcmLogReader::~LcmLogReader() {
  if (mapped_) ::munmap(const_cast<uint8_t*>(bytes_), size_);
}

bool LcmLogReader::sync_at(size_t at) const noexcept {
  return at + 4 <= size_ && be(bytes_ + at, 4) == kSyncWord;
}

LcmLogReader::Frame LcmLogReader::frame_at(size_t at, LogEventView* event,
                                           size_t* end) const noexcept {
  // The bytes left from `at` that exist, compared with the sync word's: a cut-off start is
  // past_end.
  const size_t left = size_ - at;
  if (left < 4) {
    for (size_t i = 0; i < left; ++i)
      if (bytes_[at + i] != static_cast<uint8_t>(kSyncWord >> (24 - 8 * i))) return Frame::bad;
    return Frame::past_end;
  }
  if (!sync_at(at)) return Frame::bad;
  if (left < kHeaderBytes) return Frame::past_end;
  const uint8_t* h = bytes_ + at;
  const auto channel_bytes = static_cast<int32_t>(be(h + 20, 4));
  const auto data_bytes = static_cast<int32_t>(be(h + 24, 4));
  if (channel_bytes < 1 || channel_bytes > kMaxChannelBytes || data_bytes < 0) return Frame::bad;
  const size_t frame =
      kHeaderBytes + static_cast<size_t>(channel_bytes) + static_cast<size_t>(data_bytes);
  if (frame > left) {
    // Past the end: a log cut there (the channel, as far as it goes, must still look like one).
    for (size_t i = kHeaderBytes; i < left && i < kHeaderBytes + static_cast<size_t>(channel_bytes);
         ++i)
      if (h[i] < 0x20 || h[i] > 0x7e) return Frame::bad;
    return Frame::past_end;
  }
  for (int32_t i = 0; i < channel_bytes; ++i)
    if (h[kHeaderBytes + static_cast<size_t>(i)] < 0x20 ||
        h[kHeaderBytes + static_cast<size_t>(i)] > 0x7e)
      return Frame::bad;
  // The next event (or the end of the file) must follow: a data length too small or too large by
  // any amount lands elsewhere.
  const size_t next = at + frame;
  bool followed = true;
  if (next < size_) {
    const size_t rest = size_ - next;
    if (rest >= 4 ? !sync_at(next)
                  : be(bytes_ + next, static_cast<int>(rest)) != (kSyncWord >> (32 - 8 * rest)))
      followed = false;
  }
  if (event) {
    event->eventnum = static_cast<int64_t>(be(h + 4, 8));
    event->timestamp_us = static_cast<int64_t>(be(h + 12, 8));
    event->channel = std::string_view(reinterpret_cast<const char*>(h + kHeaderBytes),
                                      static_cast<size_t>(channel_bytes));
    event->data = h + kHeaderBytes + channel_bytes;
    event->size = data_bytes;
  }
  *end = next;
  return followed ? Frame::whole : Frame::unfollowed;
}

size_t LcmLogReader::next_whole(size_t from) const noexcept {
  // Candidates start with the sync word's first byte.
  for (size_t q = from + 1; q < size_; ++q) {
    const void* hit = std::memchr(bytes_ + q, kSyncWord >> 24, size_ - q);
    if (hit == nullptr) return size_;
    q = static_cast<size_t>(static_cast<const uint8_t*>(hit) - bytes_);
    size_t ignored = 0;
    if (frame_at(q, nullptr, &ignored) == Frame::whole) return q;
  }
  return size_;
}

bool LcmLogReader::next(LogEventView& event) noexcept {
  while (at_ < size_) {
    size_t end = 0;
    const Frame f = frame_at(at_, &event, &end);
    if (f == Frame::whole) {
      at_ = end;
      return true;
    }
    // Resynchronise: the next place a whole event starts.
    const size_t q = next_whole(at_);
    if (f == Frame::unfollowed && q >= end) {
      // No event starts inside this one: its length holds, and what follows it is corrupt (counted
      // on the next call, which starts there).
      at_ = end;
      return true;
    }
    if (q >= size_) {  // nothing whole after at_: a cut-off last event, or corrupt bytes to the end
      if (f == Frame::past_end)
        truncated_bytes_ += static_cast<int64_t>(size_ - at_);
      else {
        corrupt_bytes_ += static_cast<int64_t>(size_ - at_);
        ++corrupt_runs_;
      }
      at_ = size_;
      return false;
    }
    corrupt_bytes_ += static_cast<int64_t>(q - at_);
    ++corrupt_runs_;
    at_ = q;
  }
  return false;
}

}  // namespace hddservo::transport
