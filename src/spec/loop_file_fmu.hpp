#pragma once
// A loop file's "fmu" section (docs/fmi.md): the analog patch is an FMU; the channels read
// its variables and the functions drive its inputs.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// Fills out.patch (states from the FMU, its EquationModel with the FMU set up, zero A, B,
/// E until linearise), out.channels and out.functions from a loop file `j` with "fmu".
/// Loads the FMU (relative to `base_dir`) and instantiates it once to read its initial
/// states. Throws InputError "ORIGIN: KEY: problem" naming the FMU variable.
void fmu_loop_from_json(const nlohmann::json& j, const std::string& origin, const std::string& base_dir,
                        LoopSpec& out);

/// The FMU file a loop file names ("fmu.path" resolved beside it), or "" when it names none.
std::string loop_file_fmu_path(const nlohmann::json& j, const std::string& base_dir);

}  // namespace hybridsim
