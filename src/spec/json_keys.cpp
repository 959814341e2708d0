#include "hybridsim/spec/json_keys.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

namespace {
std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::string nearest_key(const std::string& key, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const std::string& c : candidates) {
    // "A" for "a" is a likely slip however short the key.
    const std::size_t d = lower(key) == lower(c) ? 0 : edit_distance(key, c);
    if (d < best_d) best_d = d, best = c;
  }
  return best_d <= std::max<std::size_t>(2, key.size() / 3) ? best : std::string();
}

void check_keys(const nlohmann::json& obj, const std::string& origin, const std::string& where,
                std::initializer_list<const char*> allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& key = it.key();
    if (std::any_of(allowed.begin(), allowed.end(), [&](const char* k) { return key == k; })) continue;
    std::string msg = origin + ": " + (where.empty() ? "" : where + ".") + key + ": unknown key";
    if (const std::string near = nearest_key(key, std::vector<std::string>(allowed.begin(), allowed.end()));
        !near.empty())
      msg += " (did you mean '" + near + "'?)";
    msg += "; expected one of:";
    for (const char* k : allowed) msg += std::string(" ") + k;
    throw InputError(msg);
  }
}

}  // namespace hybridsim
