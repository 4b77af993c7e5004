#include "common/config.hpp"

#include "common/format.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hddservo {
namespace {

std::string scalar_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "\"" + n.Scalar() + "\"";
  if (n.IsSequence()) return "a list";
  return "a mapping";
}

// A mapping key as text. YAML allows a list or a mapping as a key ("? [a, b]: 1"); as<std::string>()
// would throw YAML::TypedBadConversion past every ConfigError handler.
std::string key_text(const YAML::Node& key, const std::string& file, const std::string& path) {
  if (!key.IsScalar()) Config(key, file, path).fail("expected a key (a string), got " + scalar_text(key));
  return key.Scalar();
}

}  // namespace

std::string Range::describe() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "a number";
  if (hi_inf) return std::string("a number ") + (lo_open ? "> " : ">= ") + format_exact(lo);
  if (lo_inf) return "a number <= " + format_exact(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + format_exact(lo) + ", " + format_exact(hi) + "]";
}

Config::Config(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

Config Config::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the file (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

Config Config::parse(const std::string& text, const std::string& origin) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ConfigError(origin + ": expected a YAML mapping at the top level");
    return Config(root, origin, "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
}

std::string Config::child_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string Config::where() const {
  std::string w = file_;
  if (node_.IsDefined() && node_.Mark().line >= 0) w += ":" + std::to_string(node_.Mark().line + 1);
  if (!path_.empty()) w += ": " + path_;
  return w;
}

std::string Config::directory() const {
  return std::filesystem::path(file_).parent_path().string();
}

void Config::fail(const std::string& what) const { throw ConfigError(where() + ": " + what); }

void Config::fail(const std::string& key, const std::string& what) const {
  const YAML::Node child = node_.IsMap() ? node_[key] : YAML::Node();
  std::string w = file_;
  const YAML::Mark mark = (child.IsDefined() && child.Mark().line >= 0) ? child.Mark() : node_.Mark();
  if (mark.line >= 0) w += ":" + std::to_string(mark.line + 1);
  throw ConfigError(w + ": " + child_path(key) + ": " + what);
}

bool Config::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull(); }

Config Config::at(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping with key '" + key + "', got " + scalar_text(node_));
  if (!has(key)) fail("missing required key '" + key + "'");
  return Config(node_[key], file_, child_path(key));
}

std::optional<Config> Config::find(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return Config(node_[key], file_, child_path(key));
}

Config Config::at(size_t index) const {
  if (!node_.IsSequence() || index >= node_.size()) fail("expected a list with at least " + std::to_string(index + 1) + " entries");
  return Config(node_[index], file_, path_ + "[" + std::to_string(index) + "]");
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
  if (!ok || !std::isfinite(v)) fail("expected " + range.describe() + ", got " + scalar_text(node_));
  if (!range.contains(v)) fail("expected " + range.describe() + ", got " + format_exact(v));
  return v;
}

double Config::number(const std::string& key, Range range) const { return at(key).as_number(range); }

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
  const std::string expected = "a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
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

std::string Config::choice(const std::string& key, const std::vector<std::string>& allowed) const {
  const std::string v = string(key);
  if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    at(key).fail("expected one of " + list + ", got \"" + v + "\"");
  }
  return v;
}

std::string Config::choice(const std::string& key, const std::string& fallback,
                           const std::vector<std::string>& allowed) const {
  return has(key) ? choice(key, allowed) : fallback;
}

std::vector<double> Config::numbers(const std::string& key, Range range) const {
  const Config list = at(key);
  if (!list.is_sequence()) list.fail("expected a list of numbers, got " + scalar_text(list.node_));
  std::vector<double> v;
  for (size_t i = 0; i < list.size(); ++i) v.push_back(list.at(i).as_number(range));
  return v;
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
