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

}  // namespace hybridsim
