#include "common/config.hpp"

#include <new>

#include "common/format.hpp"

#include <yaml-cpp/eventhandler.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <unordered_map>

namespace hddservo {
namespace {

std::string scalar_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "\"" + n.Scalar() + "\"";
  if (n.IsSequence()) return "a list";
  return "a mapping";
}

// A mapping key as text. YAML allows a list or a mapping as a key ("? [a, b]: 1");
// as<std::string>() would throw YAML::TypedBadConversion past every ConfigError handler.
std::string key_text(const YAML::Node& key, const std::string& file, const std::string& path) {
  if (!key.IsScalar())
    Config(key, file, path).fail("expected a key (a string), got " + scalar_text(key));
  return key.Scalar();
}

// What a path that is not a regular file is, for the refusal.
std::string file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string size_limit_text(std::size_t max_bytes, const std::string& what) {
  return "the limit of " + what + " is " + std::to_string(max_bytes) + " bytes";
}

// Walks a document's parse events, before any tree is built, for what the tree would hide or cost
// too much to build: a key given twice in one mapping (yaml-cpp's tree keeps one of them, silently)
// and a list past its limit (refused at the entry that goes over). An alias is one event, never
// expanded, so neither a self-referring anchor nor a billion laughs makes the walk loop or grow.
class StructureScan : public YAML::EventHandler {
 public:
  StructureScan(const std::string& origin, const std::vector<ListLimit>& limits)
      : origin_(origin), limits_(limits) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { leaf(mark, nullptr); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { leaf(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    leaf(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    open(mark, false);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    open(mark, true);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Frame {
    bool is_map = false;
    bool is_key = false;  // this node is a key of its parent mapping (a list or a mapping as a key)
    std::string path;     // key path, as Config names it: "seeks[3].target"
    const ListLimit* limit = nullptr;
    std::size_t entries = 0;  // list: entries so far
    bool at_key = true;       // mapping: the next node is a key
    std::string key;          // mapping: the key of the value to come
    std::unordered_map<std::string, int>
        key_lines;  // mapping: each scalar key and its line (1-based)
  };

  // Places the node that starts at `mark` in its parent; returns its key path and whether it is a
  // key. `scalar`: the node's text when it is a plain scalar (a key can then be checked for a
  // repeat).
  std::pair<std::string, bool> place(const YAML::Mark& mark, const std::string* scalar) {
    if (stack_.empty()) return {"", false};
    Frame& parent = stack_.back();
    if (!parent.is_map) {
      const std::size_t index = parent.entries++;
      const std::string path = parent.path + "[" + std::to_string(index) + "]";
      if (parent.limit && parent.entries > parent.limit->max_entries) {
        const std::string noun = parent.path.substr(parent.path.find_last_of('.') + 1);
        throw ConfigError(
            origin_ + ":" + std::to_string(mark.line + 1) + ": " + path + ": more than " +
            std::to_string(parent.limit->max_entries) + " entries; expected at most " +
            std::to_string(parent.limit->max_entries) + " " + noun + " " + parent.limit->per_what);
      }
      return {path, false};
    }
    if (parent.at_key) {
      parent.at_key = false;
      parent.key = scalar ? *scalar : "?";
      const std::string path = parent.path.empty() ? parent.key : parent.path + "." + parent.key;
      if (scalar) {
        const int line = mark.line + 1;
        const auto [it, first] = parent.key_lines.emplace(*scalar, line);
        if (!first)
          throw ConfigError(origin_ + ":" + std::to_string(line) + ": " + path + ": the key '" +
                            *scalar + "' is given twice in one mapping, at lines " +
                            std::to_string(it->second) + " and " + std::to_string(line) +
                            "; expected each key once");
      }
      return {path, true};
    }
    return {parent.path.empty() ? parent.key : parent.path + "." + parent.key, false};
  }

  // A value ends: its mapping waits for the next key.
  void value_done() {
    if (!stack_.empty() && stack_.back().is_map) stack_.back().at_key = true;
  }

  void leaf(const YAML::Mark& mark, const std::string* scalar) {
    if (!place(mark, scalar).second) value_done();
  }

  void open(const YAML::Mark& mark, bool is_map) {
    auto [path, is_key] = place(mark, nullptr);
    Frame f;
    f.is_map = is_map;
    f.is_key = is_key;
    f.path = std::move(path);
    if (!is_map)
      for (const ListLimit& l : limits_)
        if (l.path == f.path) f.limit = &l;
    stack_.push_back(std::move(f));
  }

  void close() {
    const bool was_key = stack_.back().is_key;
    stack_.pop_back();
    if (!was_key) value_done();
  }

  const std::string& origin_;
  const std::vector<ListLimit>& limits_;
  std::vector<Frame> stack_;
};

// A deep copy of `from`. Every node of it that is one of `grafts`' nodes is recorded with its copy
// in `copied_grafts`, so the copy's grafted entries are still found by identity (Config::entry).
YAML::Node deep_copy(const YAML::Node& from, const std::vector<YAML::Node>& grafts,
                     std::vector<std::pair<YAML::Node, YAML::Node>>& copied_grafts) {
  // An absent entry (a lookup of a missing key) has no type to ask for: it stays absent.
  if (!from.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
  YAML::Node to;
  switch (from.Type()) {
    case YAML::NodeType::Map:
      to = YAML::Node(YAML::NodeType::Map);
      for (const auto& kv : from)
        to.force_insert(deep_copy(kv.first, grafts, copied_grafts),
                        deep_copy(kv.second, grafts, copied_grafts));
      break;
    case YAML::NodeType::Sequence:
      to = YAML::Node(YAML::NodeType::Sequence);
      for (const auto& item : from) to.push_back(deep_copy(item, grafts, copied_grafts));
      break;
    case YAML::NodeType::Scalar:
      to = YAML::Node(from.Scalar());
      break;
    case YAML::NodeType::Null:
      to = YAML::Node(YAML::NodeType::Null);
      break;
    case YAML::NodeType::Undefined:
      return YAML::Node(YAML::NodeType::Undefined);
  }
  to.SetTag(from.Tag());
  to.SetStyle(from.Style());
  for (const YAML::Node& g : grafts)
    if (g.is(from)) copied_grafts.emplace_back(g, to);
  return to;
}

// The child `key` (or `index`) of a marks tree, never inserting one (a const lookup).
YAML::Node marks_child(const YAML::Node& marks, const std::string& key) {
  if (!marks.IsDefined() || !marks.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  // A key the marks tree lacks (grafted into the copy after it was made) has no marks: an absent
  // node, never the lookup's invalid one, whose every later use throws YAML::InvalidNode.
  for (const auto& kv : marks)
    if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.second;
  return YAML::Node(YAML::NodeType::Undefined);
}
YAML::Node marks_child(const YAML::Node& marks, size_t index) {
  if (!marks.IsDefined() || !marks.IsSequence() || index >= marks.size())
    return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& m = marks;
  return m[index];
}

}  // namespace

std::string read_config_text(const std::string& path, std::size_t max_bytes) {
  return read_checked_text(path, max_bytes, "a regular YAML file", "a configuration file");
}

std::string read_checked_text(const std::string& path, std::size_t max_bytes,
                              const std::string& expected, const std::string& what) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer (forever). The type is
  // taken from the open descriptor, so what is checked is what is read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw ConfigError(path + ": cannot open the file (" + std::strerror(errno) + ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw ConfigError(path + ": cannot read the file (" + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode))
    throw ConfigError(path + ": " + file_kind(st.st_mode) + ", expected " + expected);
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    throw ConfigError(path + ": " + std::to_string(st.st_size) +
                      " bytes, too large: " + size_limit_text(max_bytes, what));
  // Read at most one byte past the limit: a file that grew since fstat is refused all the same.
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ConfigError(path + ": cannot read the file (" + std::strerror(errno) + ")");
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes)
      throw ConfigError(path + ": more than " + std::to_string(max_bytes) +
                        " bytes, too large: " + size_limit_text(max_bytes, what));
  }
  return text;
}

std::string Range::describe() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "a number";
  if (hi_inf) return std::string("a number ") + (lo_open ? "> " : ">= ") + format_exact(lo);
  if (lo_inf) return "a number <= " + format_exact(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + format_exact(lo) + ", " +
         format_exact(hi) + "]";
}

Config::Config(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

// The marks to keep: the original's own tree for a Config that is no copy (its marks_ is the
// default node: defined, type null, no mark), else the tree its marks came from.
Config::Config(const Config& other)
    : marks_(other.marks_.IsDefined() && !other.marks_.Mark().is_null() ? other.marks_
                                                                        : other.node_),
      file_(other.file_),
      path_(other.path_) {
  std::vector<YAML::Node> grafted;
  if (other.grafts_)
    for (const Graft& g : *other.grafts_) grafted.push_back(g.node);
  std::vector<std::pair<YAML::Node, YAML::Node>> copied;
  node_ = deep_copy(other.node_, grafted, copied);
  if (other.grafts_) {
    // Rebound with reset(), never assigned: a YAML::Node assignment writes through into the
    // original's tree.
    auto grafts = std::make_shared<std::vector<Graft>>();
    for (const Graft& g : *other.grafts_) {
      YAML::Node node = g.node;
      for (const auto& [original, copy] : copied)
        if (original.is(g.node)) node.reset(copy);
      grafts->push_back({node, g.file, g.path, g.marks});
    }
    grafts_ = std::move(grafts);
  }
}

Config& Config::operator=(const Config& other) {
  if (this != &other) *this = Config(other);
  return *this;
}

Config& Config::operator=(Config&& other) noexcept {
  if (this != &other) {
    this->~Config();
    new (this) Config(std::move(other));
  }
  return *this;
}

YAML::Mark Config::mark() const {
  if (node_.IsDefined() && !node_.Mark().is_null()) return node_.Mark();
  return marks_.IsDefined() ? marks_.Mark() : YAML::Mark::null_mark();
}

Config Config::load_file(const std::string& path, const std::vector<ListLimit>& limits) {
  return parse(read_config_text(path), path, limits);
}

Config Config::parse(const std::string& text, const std::string& origin,
                     const std::vector<ListLimit>& limits) {
  try {
    {
      std::istringstream in(text);
      YAML::Parser events(in);
      StructureScan scan(origin, limits);
      events.HandleNextDocument(scan);  // the first document, the one YAML::Load reads
    }
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ConfigError(origin + ": expected a YAML mapping at the top level");
    return Config(root, origin, "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) +
                      ": malformed YAML: " + e.msg);
  }
}

std::string Config::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string Config::where() const {
  std::string w = file_;
  if (mark().line >= 0) w += ":" + std::to_string(mark().line + 1);
  if (!path_.empty()) w += ": " + path_;
  return w;
}

std::string Config::directory() const {
  return std::filesystem::path(file_).parent_path().string();
}

void Config::fail(const std::string& what) const { throw ConfigError(where() + ": " + what); }

void Config::fail(const std::string& key, const std::string& what) const {
  const Config child = entry(key);
  if (child.node_.IsDefined() && child.mark().line >= 0) child.fail(what);
  // No line of its own (an absent key, or a value set from the command line): the mapping's line,
  // when the entry belongs to the mapping's file.
  std::string w = child.file_;
  if (child.file_ == file_ && mark().line >= 0) w += ":" + std::to_string(mark().line + 1);
  throw ConfigError(w + ": " + child.path_ + ": " + what);
}

Config Config::entry(const std::string& key) const {
  if (!node_.IsMap()) return Config(YAML::Node(YAML::NodeType::Undefined), file_, child_path(key));
  const YAML::Node child = node_[key];
  Config c(child, file_, child_path(key));
  c.grafts_ = grafts_;
  const Graft* grafted = nullptr;
  if (grafts_ && child.IsDefined())
    for (const Graft& g : *grafts_)
      if (g.node.is(child)) {
        c.file_ = g.file;
        c.path_ = g.path;
        grafted = &g;
      }
  // A grafted entry has its own marks, never the line of the entry it replaced. Assigned once: a
  // second assignment to a YAML::Node writes through into the node it refers to (the original's
  // tree).
  c.marks_ = grafted ? grafted->marks : marks_child(marks_, key);
  return c;
}

void Config::graft(const std::string& key, const Config& value) {
  if (!node_.IsMap()) fail("expected a mapping to set '" + key + "' in, got " + scalar_text(node_));
  node_[key] = value.node_;
  auto grafts = grafts_ ? std::make_shared<std::vector<Graft>>(*grafts_)
                        : std::make_shared<std::vector<Graft>>();
  const bool own_mark = value.node_.IsDefined() && !value.node_.Mark().is_null();
  grafts->push_back({value.node_, value.file_, value.path_,
                     own_mark || !value.marks_.IsDefined() ? value.node_ : value.marks_});
  grafts_ = std::move(grafts);
}

bool Config::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

Config Config::at(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping with key '" + key + "', got " + scalar_text(node_));
  if (!has(key)) fail("missing required key '" + key + "'");
  return entry(key);
}

std::optional<Config> Config::find(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return entry(key);
}

Config Config::at(size_t index) const {
  if (!node_.IsSequence() || index >= node_.size())
    fail("expected a list with at least " + std::to_string(index + 1) + " entries");
  Config c(node_[index], file_, path_ + "[" + std::to_string(index) + "]");
  c.marks_ = marks_child(marks_, index);
  c.grafts_ = grafts_;
  return c;
}

size_t Config::size() const { return node_.IsSequence() ? node_.size() : 0; }

std::vector<std::string> Config::keys() const {
  std::vector<std::string> k;
  if (node_.IsMap())
    for (const auto& kv : node_) k.push_back(key_text(kv.first, file_, path_));
  return k;
}

double Config::as_number(Range range) const {
  double v = 0.0;
  bool ok = node_.IsScalar();
  if (ok) {
    try {
      v = node_.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok || !std::isfinite(v))
    fail("expected " + range.describe() + ", got " + scalar_text(node_));
  if (!range.contains(v)) fail("expected " + range.describe() + ", got " + format_exact(v));
  return v;
}

double Config::number(const std::string& key, Range range) const {
  return at(key).as_number(range);
}

double Config::number(const std::string& key, double fallback, Range range) const {
  return has(key) ? number(key, range) : fallback;
}

long Config::integer(const std::string& key, long lo, long hi) const {
  const Config c = at(key);
  long v = 0;
  bool ok = c.node_.IsScalar();
  if (ok) {
    try {
      v = c.node_.as<long>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  const std::string expected =
      "a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!ok) c.fail("expected " + expected + ", got " + scalar_text(c.node_));
  if (v < lo || v > hi) c.fail("expected " + expected + ", got " + std::to_string(v));
  return v;
}

long Config::integer(const std::string& key, long fallback, long lo, long hi) const {
  return has(key) ? integer(key, lo, hi) : fallback;
}

bool Config::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const Config c = at(key);
  try {
    return c.node_.as<bool>();
  } catch (const YAML::Exception&) {
    c.fail("expected true or false, got " + scalar_text(c.node_));
  }
}

std::string Config::string(const std::string& key) const {
  const Config c = at(key);
  if (!c.node_.IsScalar()) c.fail("expected a string, got " + scalar_text(c.node_));
  return c.node_.Scalar();
}

std::string Config::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

void Config::fail_not_one_of(const std::string& key, const std::string& expected) const {
  fail(key, "expected " + expected + ", got " + scalar_text(entry(key).node_));
}

std::vector<double> Config::numbers(const std::string& key, Range range) const {
  const Config list = at(key);
  if (!list.is_sequence()) list.fail("expected a list of numbers, got " + scalar_text(list.node_));
  std::vector<double> v;
  for (size_t i = 0; i < list.size(); ++i) v.push_back(list.at(i).as_number(range));
  return v;
}

namespace {

// with_include's walk: `chain` holds the canonical path of every file that includes this one,
// outermost first.
Config resolve_include(const Config& c, const std::vector<std::string>& allowed,
                       std::vector<std::string> chain) {
  if (!c.is_map() || !c.has("include")) return c;
  const Config key = c.at("include");
  if (!key.node().IsScalar())
    key.fail("expected the name of a YAML file to include, got " + scalar_text(key.node()));
  const std::string rel = key.node().Scalar();
  const std::filesystem::path p = (std::filesystem::path(c.directory()) / rel).lexically_normal();
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(p, ec);
  const std::string id = ec ? p.string() : canonical.string();
  if (std::find(chain.begin(), chain.end(), id) != chain.end()) {
    std::string cycle;
    for (const std::string& f : chain) cycle += f + " -> ";
    key.fail("include cycle: " + cycle + id + "; expected a file that does not include itself");
  }
  chain.push_back(id);
  std::optional<Config> loaded;
  try {
    loaded = Config::load_file(p.string());
  } catch (const ConfigError& e) {
    key.fail(std::string("cannot include the file it names: ") + e.what());
  }
  // The included mapping stands where the including one does: its keys are named with this path.
  Config base(loaded->node(), loaded->file(), c.path());
  std::vector<std::string> known = allowed;
  known.push_back("include");
  try {
    base.expect_only(known);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(e.what()) + " (in the file included by " + key.where() + ")");
  }
  base = resolve_include(base, allowed, chain);
  for (const std::string& k : c.keys())  // a null value too: it unsets the included key
    if (k != "include")
      base.graft(k, Config(c.node()[k], c.file(), c.path().empty() ? k : c.path() + "." + k));
  return base;
}

}  // namespace

Config Config::with_include(const std::vector<std::string>& allowed) const {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::weakly_canonical(file_, ec);
  return resolve_include(*this, allowed, {ec ? file_ : self.string()});
}

void Config::expect_only(const std::vector<std::string>& known) const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = key_text(kv.first, file_, path_);
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string list;
      for (const auto& a : known) list += (list.empty() ? "" : ", ") + a;
      fail(k, "unknown key; expected one of: " + list);
    }
  }
}

}  // namespace hddservo
