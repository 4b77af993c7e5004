#include "common/launch_key.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace hddservo {

uint64_t draw_launch_key() {
  uint64_t key = 0;
  while (key == 0) {
    const ssize_t n = getrandom(&key, sizeof key, 0);
    if (n != static_cast<ssize_t>(sizeof key)) {
      if (n < 0 && errno == EINTR) continue;
      throw std::runtime_error(std::string("getrandom: cannot draw the launch key: ") +
                               std::strerror(errno));
    }
  }
  return key;
}

std::string format_launch_key(uint64_t key) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, key >>= 4) s[static_cast<size_t>(i)] = digits[key & 0xf];
  return s;
}

uint64_t parse_launch_key(const std::string& text, const std::string& where) {
  uint64_t key = 0;
  bool ok = text.size() == 16;
  for (char c : text) {
    const int d = c >= '0' && c <= '9'   ? c - '0'
                  : c >= 'a' && c <= 'f' ? c - 'a' + 10
                  : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                         : -1;
    ok = ok && d >= 0;
    key = (key << 4) | static_cast<uint64_t>(d < 0 ? 0 : d);
  }
  if (!ok)
    throw std::runtime_error(where + ": expected the launch key as 16 hex digits, got '" + text +
                             "'");
  return key;
}

uint64_t launch_key_from_environment() {
  const char* v = std::getenv(kLaunchKeyEnv);
  return v == nullptr ? 0 : parse_launch_key(v, kLaunchKeyEnv);
}

void write_launch_key_file(const std::string& dir, uint64_t key) {
  const std::string path = dir + "/" + kLaunchKeyFile;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0)
    throw std::runtime_error(path + ": cannot write the launch key: " + std::strerror(errno));
  const std::string text = format_launch_key(key) + "\n";
  const bool ok = ::fchmod(fd, 0600) == 0 &&
                  ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  if (!ok)
    throw std::runtime_error(path + ": cannot write the launch key: " + std::strerror(errno));
}

uint64_t read_launch_key_file(const std::string& dir, bool& found) {
  const std::string path = dir + "/" + kLaunchKeyFile;
  std::ifstream in(path);
  found = static_cast<bool>(in);
  if (!found) return 0;
  std::string text;
  in >> text;
  return parse_launch_key(text, path);
}

}  // namespace hddservo
