#pragma once
// An FMU (FMI 2.0 or 3.0 Model Exchange) as read from its archive: what its
// modelDescription.xml declares, and, when asked for, its platform binary unpacked into a
// private directory and loaded. Immutable once loaded: copies of a LoopSpec share one, and
// every user makes its own FmuInstance (fmu_instance.hpp).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hybridsim::fmi {

/// A problem with an FMU or with what is asked of it: the message names the file and the
/// variable (the spec layer adds the loop file and key and turns it into an InputError).
class FmuError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class FmiVersion { Fmi2, Fmi3 };

/// One model variable as declared (an FMI 3 array is one variable with dimensions).
struct FmuVariable {
  std::string name;
  std::uint32_t vr = 0;     ///< value reference
  std::string type;         ///< "Real", "Integer", ... (FMI 2) or "Float64", "Int32", ... (FMI 3)
  std::string causality;    ///< "parameter", "input", "output", "local", ...
  std::string variability;  ///< "constant", "fixed", "tunable", "discrete", "continuous"
  std::string initial;      ///< "exact", "approx", "calculated" or "" (not given)
  std::string unit;         ///< its own or its declared type's
  std::string description;
  std::vector<std::string> start;  ///< start value(s) as written (several for an array)
  std::vector<std::size_t> dims;   ///< sizes of an FMI 3 array's dimensions (empty: scalar)
  long derivative_of = -1;         ///< index of the state variable it is the derivative of

  /// Number of elements (1 for a scalar).
  std::size_t size() const;
  /// Float64 (FMI 3) or Real (FMI 2): the only type hybridsim reads and writes.
  bool is_real() const { return type == "Real" || type == "Float64"; }
};

/// One scalar element of a variable: element `offset` (row-major) of variables[var].
struct FmuElement {
  std::size_t var = 0;
  std::size_t offset = 0;
  std::string name;  ///< as named: "x", "x[2]", "A[1,3]"
};

/// What the unpacked binary exports (declared in src/fmi/fmi_api.hpp).
struct FmuBinary;

/// An FMU's model description, and optionally its loaded binary.
class FmuModel {
 public:
  /// Reads `path` (a .fmu zip archive). `with_binary`: also unpack the binary for this
  /// platform (and the resources) into a private directory, removed when the model is
  /// destroyed or at exit, and load it. Throws FmuError "PATH: problem" for a corrupt or
  /// truncated archive, malformed XML, no Model Exchange interface (with_binary), no binary
  /// for this platform, a binary that does not export the standard's functions.
  static std::shared_ptr<const FmuModel> load(const std::string& path, bool with_binary);
  ~FmuModel();
  FmuModel(const FmuModel&) = delete;
  FmuModel& operator=(const FmuModel&) = delete;

  const std::string& path() const { return path_; }
  FmiVersion version() const { return version_; }
  const std::string& version_text() const { return version_text_; }
  const std::string& model_name() const { return model_name_; }
  const std::string& token() const { return token_; }  ///< guid / instantiationToken
  bool model_exchange() const { return !me_identifier_.empty(); }
  bool co_simulation() const { return co_simulation_; }
  const std::string& identifier() const { return me_identifier_; }
  bool provides_directional_derivatives() const { return directional_; }
  bool needs_completed_integrator_step() const { return needs_completed_step_; }
  std::size_t event_indicators() const { return event_indicators_; }
  const std::vector<FmuVariable>& variables() const { return variables_; }

  /// The continuous states in the standard's order (the order of the derivatives in
  /// ModelStructure), each an element of its state variable.
  const std::vector<FmuElement>& states() const { return states_; }
  /// The derivative element of each state, in the same order.
  const std::vector<FmuElement>& derivatives() const { return derivatives_; }

  /// The variable index of `name`, or nullopt.
  std::optional<std::size_t> find_variable(const std::string& name) const;
  /// The element that `name` names: a scalar variable, or NAME[k] / NAME[i,j] (1-based) of
  /// an FMI 3 array. Throws FmuError naming the problem (no such variable, index out of
  /// range, an array named without its index).
  FmuElement element(const std::string& name) const;
  /// The name of element `offset` of variables[var] ("x" or "x[2]" or "A[1,3]").
  std::string element_name(std::size_t var, std::size_t offset) const;

  /// The loaded binary (null when loaded without it).
  const FmuBinary* binary() const { return binary_.get(); }
  /// The resources directory as the standard passes it: a file:// URI (FMI 2) or a path
  /// ending in '/' (FMI 3).
  const std::string& resource_location() const { return resources_; }

 private:
  FmuModel() = default;
  void read_description(const std::string& xml);
  void unpack_and_load(const std::string& archive_path);
  std::string path_, version_text_, model_name_, token_, me_identifier_, resources_;
  FmiVersion version_ = FmiVersion::Fmi2;
  bool co_simulation_ = false, directional_ = false, needs_completed_step_ = false;
  std::size_t event_indicators_ = 0;
  std::vector<FmuVariable> variables_;
  std::vector<FmuElement> states_, derivatives_;
  std::string unpack_dir_;
  std::unique_ptr<FmuBinary> binary_;
};

/// The platform's binaries directory name as the standard spells it ("linux64" in FMI 2,
/// "x86_64-linux" in FMI 3).
std::string platform_dir(FmiVersion v);

}  // namespace hybridsim::fmi
