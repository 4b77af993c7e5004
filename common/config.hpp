#pragma once
// YAML configuration read into plain structs, checked once at configure time.
//
// A Config wraps one YAML node together with the file it came from and its key path, so every
// error names the file, the line, the key and what was expected:
//   config/plants/ieej_v1.yaml:14: plant.modes[2].zeta: expected a number in [0, 1], got "-0.2"
// Nothing here is used after start-up; a bad file is refused before any process starts its loop.
#include <yaml-cpp/yaml.h>

#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hddservo {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // true: lo itself is excluded
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false}; }
  bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
  std::string describe() const;
};

class Config {
 public:
  // Loads a file; a missing file or a YAML syntax error is a ConfigError naming file and line.
  static Config load_file(const std::string& path);
  // Parses text (for tests and for scenarios embedded in messages); `origin` stands in for the file.
  static Config parse(const std::string& text, const std::string& origin);

  Config(YAML::Node node, std::string file, std::string path);

  bool has(const std::string& key) const;
  Config at(const std::string& key) const;         // required mapping entry
  std::optional<Config> find(const std::string& key) const;
  Config at(size_t index) const;                   // sequence element
  size_t size() const;                             // sequence length (0 if not a sequence)
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_map() const { return node_.IsMap(); }
  std::vector<std::string> keys() const;

  double number(const std::string& key, Range range = {}) const;
  double number(const std::string& key, double fallback, Range range) const;
  double as_number(Range range = {}) const;
  long integer(const std::string& key, long lo, long hi) const;
  long integer(const std::string& key, long fallback, long lo, long hi) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  std::string choice(const std::string& key, const std::vector<std::string>& allowed) const;
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed) const;
  std::vector<double> numbers(const std::string& key, Range range = {}) const;

  // Rejects keys that are not in `known`: a misspelt key must not be silently ignored.
  void expect_only(const std::vector<std::string>& known) const;

  [[noreturn]] void fail(const std::string& what) const;               // error at this node
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;  // at a child key

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string where() const;  // "file:line: path"
  const YAML::Node& node() const { return node_; }
  // Directory of the file, for resolving relative includes ("plant: ../plants/ieej_v1.yaml").
  std::string directory() const;

 private:
  std::string child_path(const std::string& key) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

}  // namespace hddservo
