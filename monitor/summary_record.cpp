#include "monitor/summary_record.hpp"

#include <algorithm>

namespace hddservo::monitor {

void to_json(nlohmann::json& j, const Number& n) { j = n.value; }

void from_json(const nlohmann::json& j, Number& n) {
  if (!j.is_number()) throw SummaryKeyError("", "expected a number, got " + j.dump());
  n.value = j;
}

bool Summary::has_failure(const std::string& why) const {
  return std::find(failures.begin(), failures.end(), why) != failures.end();
}

namespace summary_detail {
void rethrow_under(const std::string& key) {
  try {
    throw;
  } catch (const SummaryKeyError& e) {
    throw SummaryKeyError(e.path.empty() ? key : key + "." + e.path, e.detail);
  } catch (const std::exception& e) {
    throw SummaryKeyError(key, e.what());
  }
}
}  // namespace summary_detail

Summary summary_from_json(const nlohmann::json& j, const std::string& source) {
  try {
    return j.get<Summary>();
  } catch (const SummaryKeyError& e) {
    throw SummaryKeyError(e.path, source + ": summary.json: " +
                                      (e.path.empty() ? "" : "key `" + e.path + "`: ") + e.detail);
  }
}

nlohmann::json summary_to_json(const Summary& s) { return s; }

nlohmann::json Summary::as_json() const { return *this; }

namespace {
using summary_detail::is_nullable;
using summary_detail::is_optional;

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};
template <class T>
struct is_map : std::false_type {};
template <class T>
struct is_map<std::map<std::string, T>> : std::true_type {};

template <class V>
std::string type_name() {
  if constexpr (Record<V>)
    return "object";
  else if constexpr (std::is_same_v<V, bool>)
    return "boolean";
  else if constexpr (std::is_integral_v<V>)
    return "integer";
  else if constexpr (std::is_floating_point_v<V> || std::is_same_v<V, Number>)
    return "number";
  else if constexpr (std::is_same_v<V, std::string>)
    return "string";
  else if constexpr (std::is_same_v<V, SampleRun> || std::is_same_v<V, std::array<int64_t, 2>>)
    return "[integer, integer]";
  else if constexpr (is_vector<V>::value)
    return "array of " + type_name<typename V::value_type>();
  else if constexpr (is_map<V>::value)
    return "object of " + type_name<typename V::mapped_type>();
  else if constexpr (is_nullable<V>::value || is_optional<V>::value)
    return type_name<typename V::value_type>();
  else
    return "JSON";
}

template <class V>
void describe(std::vector<SummaryKey>& out, const std::string& path, bool optional, bool nullable);

template <class R>
void describe_fields(std::vector<SummaryKey>& out, const std::string& prefix) {
  R probe{};
  R::fields(probe, [&](const char* key, auto& member) {
    describe<std::decay_t<decltype(member)>>(out, prefix.empty() ? key : prefix + "." + key, false,
                                             false);
  });
}

template <class V>
void describe(std::vector<SummaryKey>& out, const std::string& path, bool optional, bool nullable) {
  if constexpr (is_nullable<V>::value) {
    describe<typename V::value_type>(out, path, optional, true);
  } else if constexpr (is_optional<V>::value) {
    describe<typename V::value_type>(out, path, true, nullable);
  } else {
    out.push_back({path, type_name<V>(), optional, nullable});
    if constexpr (Record<V>) {
      describe_fields<V>(out, path);
    } else if constexpr (is_vector<V>::value) {
      if constexpr (Record<typename V::value_type>)
        describe_fields<typename V::value_type>(out, path + "[]");
    } else if constexpr (is_map<V>::value) {
      if constexpr (Record<typename V::mapped_type>) {
        out.push_back({path + ".<name>", "object", false, false});
        describe_fields<typename V::mapped_type>(out, path + ".<name>");
      }
    }
  }
}
}  // namespace

std::vector<SummaryKey> summary_keys() {
  std::vector<SummaryKey> keys;
  describe_fields<Summary>(keys, "");
  keys.push_back(
      {"passed", "boolean", false, false});  // Summary::passed(): no failures and not ended early
  return keys;
}

std::string summary_key_table() {
  std::string t = std::string(kSummaryKeysBegin) + "\n\n| key | type |\n|---|---|\n";
  for (const SummaryKey& k : summary_keys())
    t += "| `" + k.path + "` | " + k.type + (k.nullable ? " or null" : "") +
         (k.optional ? " (absent in some runs)" : "") + " |\n";
  return t + "\n" + kSummaryKeysEnd + "\n";
}

}  // namespace hddservo::monitor
