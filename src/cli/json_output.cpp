#include "json_output.hpp"

#include <fstream>
#include <iostream>

#include "hybridsim/errors.hpp"

namespace hybridsim::cli {

void write_json_output(const std::string& path, const nlohmann::json& j, const std::string& flag) {
  if (path == "-") {
    std::cout << j.dump(2) << '\n' << std::flush;
    if (!std::cout) throw RunError(flag + ": stdout: write failed");
    return;
  }
  std::ofstream f(path);
  if (!f) throw InputError(flag + ": " + path + ": cannot open for writing");
  f << j.dump(2) << '\n';
  f.flush();
  if (!f) throw RunError(flag + ": " + path + ": write failed");
}

}  // namespace hybridsim::cli
