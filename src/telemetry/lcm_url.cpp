// LCM URLs: the one a run will use, and a check of its form before LCM opens it.
#include "hybridsim/telemetry/lcm_url.hpp"

#include <cstdio>
#include <cstdlib>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {
constexpr const char* kLcmBuiltinDefault = "udpm://239.255.76.67:7667?ttl=0";
}  // namespace

std::string effective_lcm_url(const std::string& given) {
  std::string url = given;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env && *env ? env : kLcmBuiltinDefault;
  }
  // LCM opens file:// logs for reading unless told otherwise; a run writes.
  if (url.rfind("file://", 0) == 0 && url.find("mode=") == std::string::npos)
    url += url.find('?') == std::string::npos ? "?mode=w" : "&mode=w";
  return url;
}

void check_lcm_url(const std::string& given) {
  const bool from_env = given.empty();
  const std::string url = effective_lcm_url(given);
  const std::string who = from_env && std::getenv("LCM_DEFAULT_URL") ? "LCM_DEFAULT_URL" : "--lcm-url";
  auto bad = [&](const std::string& why) {
    return InputError(who + ": '" + url + "': " + why +
                      " (expected udpm://GROUP:PORT?ttl=N, file://PATH, memq:// or tcpq://HOST:PORT; "
                      "--no-lcm runs without LCM)");
  };
  const auto sep = url.find("://");
  if (sep == std::string::npos || sep == 0) throw bad("not an LCM URL");
  const std::string provider = url.substr(0, sep);
  std::string rest = url.substr(sep + 3), network = rest, args;
  if (const auto q = rest.find('?'); q != std::string::npos)
    network = rest.substr(0, q), args = rest.substr(q + 1);
  if (provider == "udpm" || provider == "mpudpm") {
    if (network.empty()) return;  // LCM's default group and port
    const auto colon = network.rfind(':');
    const std::string host = network.substr(0, colon);
    unsigned b[4];
    char tail = 0;
    if (std::sscanf(host.c_str(), "%u.%u.%u.%u%c", &b[0], &b[1], &b[2], &b[3], &tail) != 4 || b[0] > 255 ||
        b[1] > 255 || b[2] > 255 || b[3] > 255)
      throw bad("'" + host + "' is not an IPv4 multicast address");
    if (b[0] < 224 || b[0] > 239)
      throw bad("'" + host + "' is not a multicast address (224.0.0.0 to 239.255.255.255)");
    if (colon != std::string::npos) {
      const std::string port = network.substr(colon + 1);
      char* end = nullptr;
      const long p = std::strtol(port.c_str(), &end, 10);
      if (port.empty() || *end || p < 1 || p > 65535) throw bad("port '" + port + "' is not 1 to 65535");
    }
    for (std::size_t i = 0; i < args.size();) {
      auto amp = args.find('&', i);
      if (amp == std::string::npos) amp = args.size();
      const std::string kv = args.substr(i, amp - i);
      i = amp + 1;
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq);
      if (k != "ttl" && k != "recv_buf_size" && k != "transmit_only")
        throw bad("unknown udpm option '" + k + "'");
      if (eq == std::string::npos) throw bad("option '" + k + "' needs a value");
      const std::string v = kv.substr(eq + 1);
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 0 || (k == "ttl" && n > 255)) throw bad("bad value '" + v + "' for " + k);
    }
  } else if (provider == "file") {
    if (network.empty()) throw bad("file:// needs a path");
    if (!args.empty() && args.find("mode=r") != std::string::npos && args.find("mode=r") + 6 == args.size())
      throw bad("a run cannot publish to a file opened for reading (mode=r)");
  } else if (provider == "memq" || provider == "tcpq") {
    // LCM checks these itself.
  } else {
    throw bad("unknown LCM provider '" + provider + "'");
  }
}

std::string lcm_log_path(const std::string& given) {
  const std::string url = effective_lcm_url(given);
  if (url.rfind("file://", 0) != 0 || url.find("mode=r") != std::string::npos) return "";
  return url.substr(7, url.find('?') - 7);
}

}  // namespace hybridsim
