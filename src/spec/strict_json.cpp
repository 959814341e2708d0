// parse_strict_json (strict_json.hpp): duplicate keys found while parsing, through the
// parser's callback, with the key path of each so that the message says where.
#include "hybridsim/spec/strict_json.hpp"

#include <set>
#include <vector>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {

/// One open object or array while parsing.
struct Level {
  bool object = false;
  std::set<std::string> keys;  // an object's keys so far
  std::string key;             // an object's current key
  std::size_t index = 0;       // an array's current element
};

std::string path_of(const std::vector<Level>& open, std::size_t levels) {
  std::string p;
  for (std::size_t i = 0; i < levels; ++i) {
    if (open[i].object)
      p += (p.empty() ? "" : ".") + open[i].key;
    else
      p += "[" + std::to_string(open[i].index) + "]";
  }
  return p;
}

}  // namespace

nlohmann::json parse_strict_json(const std::string& text, const std::string& origin) {
  using E = nlohmann::json::parse_event_t;
  std::vector<Level> open;
  // An element of an array is done: the array moves to its next index.
  const auto element_done = [&] {
    if (!open.empty() && !open.back().object) ++open.back().index;
  };
  const nlohmann::json::parser_callback_t cb = [&](int, E event, nlohmann::json& parsed) {
    switch (event) {
      case E::object_start:
      case E::array_start:
        open.push_back(Level{event == E::object_start, {}, {}, 0});
        break;
      case E::key: {
        Level& l = open.back();
        l.key = parsed.get<std::string>();
        if (!l.keys.insert(l.key).second)
          throw InputError(origin + ": " + path_of(open, open.size()) + ": duplicate key '" + l.key +
                           "' (a key may appear once in an object)");
        break;
      }
      case E::object_end:
      case E::array_end:
        open.pop_back();
        element_done();
        break;
      case E::value:
        element_done();
        break;
    }
    return true;
  };
  return nlohmann::json::parse(text, cb);
}

}  // namespace hybridsim
