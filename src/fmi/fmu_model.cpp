#include "hybridsim/fmi/fmu_model.hpp"

#include <dlfcn.h>

#include <filesystem>

#include "fmi_api.hpp"
#include "fmu_archive.hpp"

namespace hybridsim::fmi {

std::string platform_dir(FmiVersion v) {
#if defined(__x86_64__) && defined(__linux__)
  return v == FmiVersion::Fmi2 ? "linux64" : "x86_64-linux";
#elif defined(__aarch64__) && defined(__linux__)
  return v == FmiVersion::Fmi2 ? "linux64" : "aarch64-linux";  // FMI 2 names no ARM platform
#else
  (void)v;
  return "unsupported-platform";
#endif
}

FmuBinary::~FmuBinary() {
  if (handle) dlclose(handle);
}

namespace {

// Looks up one exported function; `required` calls are an error when missing.
template <class F>
void bind(void* handle, const std::string& id, const char* name, F& fn, bool required,
          const std::string& where) {
  // FMI 2 binaries may prefix their exports with the model identifier (FMI2_FUNCTION_PREFIX);
  // the standard's shared libraries export the plain names.
  void* p = dlsym(handle, name);
  if (!p) p = dlsym(handle, (id + "_" + name).c_str());
  if (!p && required) throw FmuError(where + ": the binary does not export " + name);
  fn = reinterpret_cast<F>(p);
}

void bind_fmi2(FmuBinary& b, const std::string& id, const std::string& w) {
  Fmi2Api& a = b.fmi2;
  void* h = b.handle;
  bind(h, id, "fmi2Instantiate", a.instantiate, true, w);
  bind(h, id, "fmi2FreeInstance", a.free_instance, true, w);
  bind(h, id, "fmi2SetupExperiment", a.setup_experiment, true, w);
  bind(h, id, "fmi2EnterInitializationMode", a.enter_initialization_mode, true, w);
  bind(h, id, "fmi2ExitInitializationMode", a.exit_initialization_mode, true, w);
  bind(h, id, "fmi2Terminate", a.terminate, true, w);
  bind(h, id, "fmi2GetReal", a.get_real, true, w);
  bind(h, id, "fmi2SetReal", a.set_real, true, w);
  bind(h, id, "fmi2NewDiscreteStates", a.new_discrete_states, true, w);
  bind(h, id, "fmi2EnterContinuousTimeMode", a.enter_continuous_time_mode, true, w);
  bind(h, id, "fmi2SetTime", a.set_time, true, w);
  bind(h, id, "fmi2SetContinuousStates", a.set_continuous_states, true, w);
  bind(h, id, "fmi2GetDerivatives", a.get_derivatives, true, w);
  bind(h, id, "fmi2GetContinuousStates", a.get_continuous_states, true, w);
  bind(h, id, "fmi2GetDirectionalDerivative", a.get_directional_derivative, false, w);
}

void bind_fmi3(FmuBinary& b, const std::string& id, const std::string& w) {
  Fmi3Api& a = b.fmi3;
  void* h = b.handle;
  bind(h, id, "fmi3InstantiateModelExchange", a.instantiate_model_exchange, true, w);
  bind(h, id, "fmi3FreeInstance", a.free_instance, true, w);
  bind(h, id, "fmi3EnterInitializationMode", a.enter_initialization_mode, true, w);
  bind(h, id, "fmi3ExitInitializationMode", a.exit_initialization_mode, true, w);
  bind(h, id, "fmi3Terminate", a.terminate, true, w);
  bind(h, id, "fmi3GetFloat64", a.get_float64, true, w);
  bind(h, id, "fmi3SetFloat64", a.set_float64, true, w);
  bind(h, id, "fmi3UpdateDiscreteStates", a.update_discrete_states, true, w);
  bind(h, id, "fmi3EnterContinuousTimeMode", a.enter_continuous_time_mode, true, w);
  bind(h, id, "fmi3SetTime", a.set_time, true, w);
  bind(h, id, "fmi3SetContinuousStates", a.set_continuous_states, true, w);
  bind(h, id, "fmi3GetContinuousStateDerivatives", a.get_continuous_state_derivatives, true, w);
  bind(h, id, "fmi3GetContinuousStates", a.get_continuous_states, true, w);
  bind(h, id, "fmi3GetNumberOfContinuousStates", a.get_number_of_continuous_states, true, w);
  bind(h, id, "fmi3GetDirectionalDerivative", a.get_directional_derivative, false, w);
}

}  // namespace

std::shared_ptr<const FmuModel> FmuModel::load(const std::string& path, bool with_binary) {
  std::shared_ptr<FmuModel> m(new FmuModel());
  m->path_ = path;
  FmuArchive zip(path);
  if (!zip.contains("modelDescription.xml"))
    throw FmuError(path + ": no modelDescription.xml in the archive (not an FMU)");
  m->read_description(zip.read("modelDescription.xml"));
  if (with_binary) m->unpack_and_load(path);
  return m;
}

void FmuModel::unpack_and_load(const std::string& archive_path) {
  if (!model_exchange())
    throw FmuError(path_ + ": no Model Exchange interface (" +
                   std::string(co_simulation_ ? "Co-Simulation only" : "no interface") +
                   "); hybridsim integrates the FMU's derivatives itself");
  const std::string plat = platform_dir(version_);
  const std::string so = "binaries/" + plat + "/" + me_identifier_ + ".so";
  FmuArchive zip(archive_path);
  if (!zip.contains(so)) {
    std::string have;
    for (const auto& n : zip.names())
      if (n.rfind("binaries/", 0) == 0 && n.back() != '/') have += (have.empty() ? "" : ", ") + n;
    throw FmuError(path_ + ": no binary for this platform (" + so + ")" +
                   (have.empty() ? "; the FMU has no binaries (source-only FMUs are not built here)"
                                 : "; it has " + have));
  }
  unpack_dir_ = make_private_dir();
  try {
    zip.extract("binaries/" + plat + "/", unpack_dir_);
    zip.extract("resources/", unpack_dir_);
    const std::filesystem::path res = std::filesystem::path(unpack_dir_) / "resources";
    std::filesystem::create_directories(res);
    resources_ = version_ == FmiVersion::Fmi2 ? "file://" + res.string() + "/" : res.string() + "/";
    binary_ = std::make_unique<FmuBinary>();
    const std::string lib = unpack_dir_ + "/" + so;
    binary_->handle = dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!binary_->handle) {
      const char* why = dlerror();
      throw FmuError(path_ + ": cannot load " + so + " (" + (why ? why : "dlopen failed") + ")");
    }
    if (version_ == FmiVersion::Fmi2)
      bind_fmi2(*binary_, me_identifier_, path_ + ": " + so);
    else
      bind_fmi3(*binary_, me_identifier_, path_ + ": " + so);
  } catch (...) {
    binary_.reset();
    remove_private_dir(unpack_dir_);
    unpack_dir_.clear();
    throw;
  }
}

FmuModel::~FmuModel() {
  binary_.reset();  // dlclose before its file goes
  if (!unpack_dir_.empty()) remove_private_dir(unpack_dir_);
}

}  // namespace hybridsim::fmi
