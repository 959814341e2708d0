#pragma once
// LCM URLs: which one a run uses, and their form checked before LCM opens them.
#include <string>

namespace hybridsim {

/// The URL LCM will use for `url` ("" -> LCM_DEFAULT_URL or LCM's built-in default);
/// file:// URLs without a mode get mode=w (a run writes its log).
std::string effective_lcm_url(const std::string& url);

/// Checks an LCM URL's form (provider, address, port, options) without opening it;
/// throws InputError "--lcm-url: URL: ..." (or "LCM_DEFAULT_URL: ...") in one line.
void check_lcm_url(const std::string& url);

/// The file a file:// URL writes ("" for any other provider, or a log opened for reading).
std::string lcm_log_path(const std::string& url);

}  // namespace hybridsim
