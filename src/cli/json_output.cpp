#include "json_output.hpp"

#include "output_file.hpp"

namespace hybridsim::cli {

void write_json_output(const std::string& path, const nlohmann::json& j, const std::string& flag) {
  OutputFile out(path, flag);
  out.stream() << j.dump(2) << '\n';
  out.finish();
}

}  // namespace hybridsim::cli
