// A loop file's "timing", "update", "adc", "dac" and "solver" sections: defaults for the
// command-line flags of the same meaning (docs/loop-file.md). They are handed on as the
// flag's text, so that the command line's own parsing, units and checks apply to them.
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/choice_names.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

using nlohmann::json;

enum class Kind {
  Duration,  // "10ms" (a unit, as the flag takes it) or a number of seconds
  Flag,      // true / false
  NotFlag,   // true / false, the flag's opposite ("sample_hold": false is --no-sample-hold)
  Choice,    // one of `choices`
  Count,     // an integer >= 0
  Number,    // a finite number
};

// The values a number or duration may take on its own, whatever else is set: checked in
// the file even when the command line overrides the key (a file with "frame": "0ms" is a
// bad file, also under --frame 10ms). validate() checks the same bounds on the loop.
enum class Domain { Any, Positive, NonNegative, OpenUnit, Bits };

struct Key {
  const char* key;
  const char* flag;
  Kind kind;
  Domain domain = Domain::Any;
  std::vector<std::string> choices = {};
};

struct Section {
  const char* name;
  std::vector<Key> keys;
};

const std::vector<Section>& sections() {
  static const std::vector<Section> s = {
      {"timing",
       {{"frame", "--frame", Kind::Duration, Domain::Positive},
        {"duration", "--duration", Kind::Duration, Domain::Positive},
        {"dac_delay", "--dac-delay", Kind::Duration, Domain::Positive}}},
      {"update",
       {{"enabled", "--update", Kind::Flag},
        {"derivative", "--derivative", Kind::Choice, Domain::Any, names_of(derivative_names())},
        {"tf", "--tf", Kind::Duration, Domain::NonNegative},
        {"horizon", "--horizon", Kind::Duration, Domain::NonNegative}}},
      {"adc",
       {{"sample_hold", "--no-sample-hold", Kind::NotFlag},
        {"conversion_time", "--conversion-time", Kind::Duration, Domain::NonNegative},
        {"bits", "--adc-bits", Kind::Count, Domain::Bits},
        {"range", "--adc-range", Kind::Number, Domain::Positive},
        {"noise", "--noise", Kind::Number, Domain::NonNegative},
        {"seed", "--seed", Kind::Count}}},
      {"dac",
       {{"bits", "--dac-bits", Kind::Count, Domain::Bits},
        {"range", "--dac-range", Kind::Number, Domain::Positive}}},
      {"solver",
       {{"integrator", "--integrator", Kind::Choice, Domain::Any, names_of(integrator_names())},
        {"method", "--solver", Kind::Choice, Domain::Any, names_of(method_names())},
        {"rtol", "--rtol", Kind::Number, Domain::OpenUnit},
        {"atol", "--atol", Kind::Number, Domain::Positive}}},
  };
  return s;
}

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string value_text(const Key& k, const json& v, const std::string& origin, const std::string& where) {
  const auto fail = [&](const std::string& what) -> std::string {
    throw InputError(origin + ": " + where + ": " + what);
  };
  switch (k.kind) {
    case Kind::Duration:
      if (v.is_string()) {
        const auto& t = v.get_ref<const std::string&>();
        if (t.find_first_not_of(" \t") == std::string::npos) fail("expected a duration, e.g. \"10ms\"");
        // "40" for 40 ms would be 40 s: a string says its unit, a JSON number is seconds.
        if (t.find_first_not_of(" \t0123456789.eE+-") == std::string::npos)
          fail("\"" + t + "\" has no unit; write \"" + t + "ms\" or the like, or a JSON number of seconds");
        return t;
      }
      if (v.is_number()) {
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail("not a finite number");
        return g17(d) + "s";  // a bare number in the file is seconds, as its docs say
      }
      return fail("expected a duration: a string with a unit (\"10ms\") or a number of seconds");
    case Kind::Flag:
    case Kind::NotFlag:
      if (!v.is_boolean()) fail("expected true or false");
      return (v.get<bool>() != (k.kind == Kind::NotFlag)) ? "true" : "false";
    case Kind::Choice: {
      if (!v.is_string()) fail("expected a string");
      const auto& t = v.get_ref<const std::string&>();
      for (const auto& c : k.choices)
        if (c == t) return t;
      std::string list;
      for (const auto& c : k.choices) list += (list.empty() ? "" : ", ") + c;
      const std::string near = nearest_key(t, k.choices);
      return fail("'" + t + "' is not one of " + list +
                  (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
    case Kind::Count:
      if (!v.is_number_integer() ||
          (v.is_number_integer() && !v.is_number_unsigned() && v.get<long long>() < 0))
        fail("expected an integer >= 0");
      return std::to_string(v.get<unsigned long long>());
    case Kind::Number: {
      if (!v.is_number()) fail("expected a number");
      const double d = v.get<double>();
      if (!std::isfinite(d)) fail("not a finite number");
      return g17(d);
    }
  }
  return fail("unknown setting");
}

/// Throws "ORIGIN: WHERE (FLAG): must be ..." when the value `text` (as value_text gave it)
/// is outside the key's domain, in validate()'s words.
void check_domain(const Key& k, const std::string& text, const std::string& where) {
  if (k.domain == Domain::Any) return;
  const std::string named = where + " (" + k.flag + ")";
  if (k.domain == Domain::Bits) {
    if (std::stoull(text) > 32) throw InputError(named + ": must be 1..32 (0 = off), got " + text);
    return;
  }
  const bool duration = k.kind == Kind::Duration;
  const double v = duration ? parse_duration(text, named) : parse_number(text, named);
  const char* what = duration ? " duration" : "";
  switch (k.domain) {
    case Domain::Positive:
      if (!(v > 0)) throw InputError(named + ": must be a positive" + what + ", got " + format_short(v));
      break;
    case Domain::NonNegative:
      if (!(v >= 0)) throw InputError(named + ": must be >= 0, got " + format_short(v));
      break;
    case Domain::OpenUnit:
      if (!(v > 0 && v < 1)) throw InputError(named + ": must be in (0, 1), got " + format_short(v));
      break;
    default:
      break;
  }
}

}  // namespace

std::vector<LoopFileSetting> loop_file_settings(const json& j, const std::string& origin) {
  std::vector<LoopFileSetting> out;
  if (!j.is_object()) return out;
  for (const Section& sec : sections()) {
    const auto it = j.find(sec.name);
    if (it == j.end()) continue;
    if (!it->is_object()) throw InputError(origin + ": " + sec.name + ": expected an object");
    std::vector<std::string> allowed;
    for (const Key& k : sec.keys) allowed.push_back(k.key);
    for (auto e = it->begin(); e != it->end(); ++e) {
      const std::string where = std::string(sec.name) + "." + e.key();
      const Key* key = nullptr;
      for (const Key& k : sec.keys)
        if (e.key() == k.key) key = &k;
      if (!key) {
        const std::string near = nearest_key(e.key(), allowed);
        std::string list;  // the same wording as check_keys (json_keys.hpp)
        for (const auto& a : allowed) list += " " + a;
        throw InputError(origin + ": " + where + ": unknown key" +
                         (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                         "; expected one of:" + list);
      }
      std::string text = value_text(*key, e.value(), origin, where);
      if (where == "timing.duration" && text == "inf")
        throw InputError(
            origin + ": " + where +
            ": an endless run is asked for on the command line (--duration inf --clock realtime)");
      check_domain(*key, text, origin + ": " + where);
      out.push_back({key->flag, std::move(text), origin + ": " + where});
    }
  }
  return out;
}

}  // namespace hybridsim
