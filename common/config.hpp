#pragma once
// YAML configuration read into plain structs, checked once at configure time.
//
// A Config wraps one YAML node together with the file it came from and its key path, so every
// error names the file, the line, the key and what was expected:
//   config/plants/ieej_v1.yaml:14: plant.modes[2].zeta: expected a number in [0, 1], got "-0.2"
// Nothing here is used after start-up; a bad file is refused before any process starts its loop.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <memory>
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

// The names of an enumerated key (realtime.transport, realtime.plant_clock, refgen.profile, law,
// ...): one table per enum, and every reading of the key, from a YAML file (Config::enumerated) or
// from a command line (parse_enum), goes through it, so the names are spelt in one place and every
// refusal lists them.
template <class E>
class EnumNames {
 public:
  struct Entry {
    E value;
    const char* name;
  };
  EnumNames(std::initializer_list<Entry> entries) : entries_(entries) {}
  std::optional<E> find(const std::string& name) const {
    for (const Entry& e : entries_)
      if (name == e.name) return e.value;
    return std::nullopt;
  }
  const char* name(E value) const {
    for (const Entry& e : entries_)
      if (e.value == value) return e.name;
    return "?";
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const Entry& e : entries_) n.emplace_back(e.name);
    return n;
  }
  // "one of shm, lcm", for an error's "expected ...".
  std::string expected() const {
    std::string list;
    for (const Entry& e : entries_) list += (list.empty() ? "" : ", ") + std::string(e.name);
    return "one of " + list;
  }

 private:
  std::vector<Entry> entries_;
};

// A command-line value of an enumerated key: ConfigError "`where`: expected one of a, b, got "x""
// when it is none of the names (`where`: "--transport").
template <class E>
E parse_enum(const EnumNames<E>& names, const std::string& text, const std::string& where) {
  if (const auto v = names.find(text)) return *v;
  throw ConfigError(where + ": expected " + names.expected() + ", got \"" + text + "\"");
}

// The largest configuration file read. The largest in config/ is 3.2 kB; yaml-cpp's tree takes
// about 70 bytes of memory per byte of text (a 12 MB list of seeks took 821 MB), so 1 MiB bounds a
// load near 70 MB.
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

// The text of a file the project reads at configure time, checked before it is read: a regular file
// (a FIFO, a device, a socket or a directory is refused at once, naming what it is, and never
// opened for a blocking read) of at most `max_bytes`. Every refusal is a ConfigError naming the
// path and what was expected: "PATH: a FIFO (named pipe), expected `expected`", "PATH: N bytes, too
// large: the limit of `what` is max_bytes bytes".
std::string read_checked_text(const std::string& path, std::size_t max_bytes,
                              const std::string& expected, const std::string& what);
// A configuration file's text: read_checked_text, expected "a regular YAML file".
std::string read_config_text(const std::string& path, std::size_t max_bytes = kMaxConfigFileBytes);

// A list at key path `path` ("seeks", "plant.modes") that holds at most `max_entries` entries. The
// parse refuses the entry past the limit at its own line, while scanning, before any tree is built.
struct ListLimit {
  std::string path;
  std::size_t max_entries = 0;
  std::string per_what;  // "per scenario": completes "at most N seeks per scenario"
};

class Config {
 public:
  // Loads a file (read_config_text) and parses it. A missing file, one that is not a regular file
  // or too large, a YAML syntax error, a key given twice in one mapping or a list past its limit is
  // a ConfigError naming the file and the line.
  static Config load_file(const std::string& path, const std::vector<ListLimit>& limits = {});
  // Parses text (for tests and for scenarios embedded in messages); `origin` stands in for the
  // file.
  static Config parse(const std::string& text, const std::string& origin,
                      const std::vector<ListLimit>& limits = {});

  Config(YAML::Node node, std::string file, std::string path);
  // A copy owns its tree: editing it (graft, or the tree through node()) leaves the original as it
  // was, and the original's later edits leave the copy. Its errors still name the lines of the file
  // it came from (a YAML::Clone alone carries no marks) and its grafted entries still name their
  // own file.
  Config(const Config& other);
  Config& operator=(const Config& other);
  Config(Config&&) = default;
  // Rebinds every member: YAML::Node's own assignment writes through its handle into the node it
  // refers to (yaml-cpp's reference semantics), which would overwrite a tree another Config shares
  // (a copy's marks are the original's tree).
  Config& operator=(Config&& other) noexcept;

  // Sets `key` of this mapping to `value`, a node of another file (the scenario's plant_overrides
  // on a plant file). The mapping's tree is changed in place; the entry keeps the file, key path
  // and line it was written at, so an error in it names that file and line, not this mapping's
  // file.
  void graft(const std::string& key, const Config& value);

  bool has(const std::string& key) const;
  Config at(const std::string& key) const;  // required mapping entry
  std::optional<Config> find(const std::string& key) const;
  Config at(size_t index) const;  // sequence element
  size_t size() const;            // sequence length (0 if not a sequence)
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
  std::vector<double> numbers(const std::string& key, Range range = {}) const;
  // An enumerated key, read through its one table of names; an unknown name, a list or a mapping
  // fails at the key's line with the names it expected: "FILE:LINE: realtime.transport: expected
  // one of shm, lcm, got "udp"" (or "..., got a list").
  template <class E>
  E enumerated(const std::string& key, const EnumNames<E>& names) const {
    const Config value = at(key);
    if (value.node_.IsScalar())
      if (const auto e = names.find(value.node_.Scalar())) return *e;
    fail_not_one_of(key, names.expected());
  }
  template <class E>
  E enumerated(const std::string& key, E fallback, const EnumNames<E>& names) const {
    return has(key) ? enumerated(key, names) : fallback;
  }

  // This mapping with its `include: FILE` resolved (FILE relative to this file's directory): the
  // included file's top-level mapping is the base, and every other key written here beside
  // `include` overrides the included one of the same name (so: included file < including mapping).
  // An included file may include another. The included file's keys are checked against `allowed`
  // (with `include`) at their own lines. Errors name the including file, its line and
  // `PATH.include`: a missing or unreadable file, an include cycle (the chain of files), a value
  // that is not a file name. Entries keep the file and line they were written at, so later errors
  // in them name the included file. A mapping without `include` comes back as it is.
  Config with_include(const std::vector<std::string>& allowed) const;

  // Rejects keys that are not in `known`: a misspelt key must not be silently ignored.
  void expect_only(const std::vector<std::string>& known) const;

  [[noreturn]] void fail(const std::string& what) const;  // error at this node
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;  // at a child key

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string where() const;  // "file:line: path"
  const YAML::Node& node() const { return node_; }
  // Directory of the file, for resolving relative includes ("plant: ../plants/ieej_v1.yaml").
  std::string directory() const;

 private:
  std::string child_path(const std::string& key) const;
  // enumerated's refusal at `key`: "expected `expected`, got "x"" (or "got a list", "a mapping").
  [[noreturn]] void fail_not_one_of(const std::string& key, const std::string& expected) const;
  // Where this node was written: its own mark, or in a copy (whose nodes carry none) the
  // original's.
  YAML::Mark mark() const;
  // The entry `key` of this mapping, with the file and key path it was written at (grafted or this
  // file's).
  Config entry(const std::string& key) const;
  YAML::Node node_;
  // In a copy: the node of the tree it was copied from at the same place, read for its marks only.
  YAML::Node marks_;
  std::string file_;
  std::string path_;
  // Entries grafted from other files into this tree: the node, its file and its key path there.
  struct Graft {
    YAML::Node node;
    std::string file, path;
    YAML::Node marks;  // where it was written (a copy's grafted node carries no mark of its own)
  };
  std::shared_ptr<const std::vector<Graft>> grafts_;
};

}  // namespace hddservo
