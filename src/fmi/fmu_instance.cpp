#include "hybridsim/fmi/fmu_instance.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fmi_api.hpp"

namespace hybridsim::fmi {

namespace {

const char* status_name(int s) {
  static const char* names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
  return s >= 0 && s <= 5 ? names[s] : "an unknown status";
}

constexpr std::size_t kNoInput = static_cast<std::size_t>(-1);

double start_value(const FmuVariable& v, std::size_t k) {
  if (k >= v.start.size()) return 0.0;
  return std::strtod(v.start[k].c_str(), nullptr);
}

}  // namespace

struct FmuInstance::Impl {
  const FmuBinary* bin = nullptr;
  bool v3 = false;
  void* c = nullptr;
  bool initialised = false;
  fmi2CallbackFunctions callbacks{};
  char log[512] = {0};  // the FMU's last message (the logger must not allocate)

  // Inputs: the distinct input variables, their value references and values concatenated.
  std::vector<std::uint32_t> in_vrs;
  std::vector<double> in_values;
  std::vector<std::size_t> u_pos;  // DAC j's place in in_values (kNoInput: none)
  long f_pos = -1;
  bool inputs_sent = false;

  std::vector<double> read_buf;  // one variable's elements
  std::vector<double> last_x;
  bool x_valid = false;
  double last_t = 0;
  bool t_valid = false;

  static void log2(fmi2ComponentEnvironment env, fmi2String, fmi2Status, fmi2String, fmi2String message,
                   ...) {
    auto* self = static_cast<Impl*>(env);
    if (!self || !message) return;
    va_list ap;
    va_start(ap, message);
    std::vsnprintf(self->log, sizeof self->log, message, ap);
    va_end(ap);
  }
  static void log3(fmi3InstanceEnvironment env, fmi3Status, fmi3String, fmi3String message) {
    auto* self = static_cast<Impl*>(env);
    if (!self || !message) return;
    std::snprintf(self->log, sizeof self->log, "%s", message);
  }
};

bool FmuInstance::fail(const char* call, int status) {
  if (status == fmi2OK || status == fmi2Warning) return true;
  error_ = "FMU " + setup_->model->path() + ": " + call + " returned " + status_name(status);
  if (impl_->log[0]) error_ += std::string(" (") + impl_->log + ")";
  return false;
}

FmuInstance::FmuInstance(std::shared_ptr<const FmuSetup> setup)
    : setup_(std::move(setup)), impl_(std::make_unique<Impl>()) {
  const FmuModel& m = *setup_->model;
  if (!m.binary()) throw FmuError(m.path() + ": loaded without its binary");
  Impl& I = *impl_;
  I.bin = m.binary();
  I.v3 = m.version() == FmiVersion::Fmi3;
  nx_ = m.states().size();
  x_init_.assign(nx_, 0.0);
  I.last_x.assign(nx_, 0.0);
  std::size_t widest = 1;
  for (const auto& v : m.variables()) widest = std::max(widest, v.size());
  I.read_buf.assign(widest, 0.0);

  // Each input variable once, whole (an FMI 3 array is set with all its elements).
  std::vector<std::size_t> in_vars;
  auto add_var = [&](std::size_t var) {
    if (std::find(in_vars.begin(), in_vars.end(), var) == in_vars.end()) in_vars.push_back(var);
  };
  for (const auto& e : setup_->inputs)
    if (e) add_var(e->var);
  if (setup_->forcing) add_var(setup_->forcing->var);
  std::vector<std::size_t> base(in_vars.size());
  for (std::size_t i = 0; i < in_vars.size(); ++i) {
    const FmuVariable& v = m.variables()[in_vars[i]];
    base[i] = I.in_values.size();
    I.in_vrs.push_back(v.vr);
    for (std::size_t k = 0; k < v.size(); ++k) I.in_values.push_back(start_value(v, k));
  }
  auto position = [&](const FmuElement& e) {
    const auto i =
        static_cast<std::size_t>(std::find(in_vars.begin(), in_vars.end(), e.var) - in_vars.begin());
    return base[i] + e.offset;
  };
  for (const auto& e : setup_->inputs) I.u_pos.push_back(e ? position(*e) : kNoInput);
  if (setup_->forcing) I.f_pos = static_cast<long>(position(*setup_->forcing));

  const std::string name = m.model_name();
  auto check = [&](const char* call, int status) {
    if (!fail(call, status)) throw FmuError(error_);
  };
  if (!I.v3) {
    const Fmi2Api& a = I.bin->fmi2;
    I.callbacks = {&Impl::log2, std::calloc, std::free, nullptr, &I};
    I.c = a.instantiate(name.c_str(), fmi2ModelExchange, m.token().c_str(), m.resource_location().c_str(),
                        &I.callbacks, 0, 0);
    if (!I.c)
      throw FmuError("FMU " + m.path() + ": fmi2Instantiate failed" +
                     (I.log[0] ? std::string(" (") + I.log + ")" : ""));
    check("fmi2SetupExperiment", a.setup_experiment(I.c, 0, 0.0, 0.0, 0, 0.0));
    for (const auto& p : setup_->parameters) {
      const fmi2ValueReference vr = m.variables()[p.var].vr;
      check("fmi2SetReal (parameters)", a.set_real(I.c, &vr, 1, p.values.data()));
    }
    check("fmi2EnterInitializationMode", a.enter_initialization_mode(I.c));
    check("fmi2ExitInitializationMode", a.exit_initialization_mode(I.c));
    I.initialised = true;
    fmi2EventInfo info{};
    info.newDiscreteStatesNeeded = 1;
    for (int it = 0; info.newDiscreteStatesNeeded && it < 1000; ++it) {
      check("fmi2NewDiscreteStates", a.new_discrete_states(I.c, &info));
      if (info.terminateSimulation) throw FmuError("FMU " + m.path() + ": terminated during initialisation");
    }
    if (info.nextEventTimeDefined)
      throw FmuError("FMU " + m.path() + ": it schedules a time event (at t = " +
                     std::to_string(info.nextEventTime) + " s); hybridsim does not handle FMU events");
    check("fmi2EnterContinuousTimeMode", a.enter_continuous_time_mode(I.c));
    if (nx_) check("fmi2GetContinuousStates", a.get_continuous_states(I.c, x_init_.data(), nx_));
  } else {
    const Fmi3Api& a = I.bin->fmi3;
    const std::string res = m.resource_location();
    I.c = a.instantiate_model_exchange(name.c_str(), m.token().c_str(), res.c_str(), false, false, &I,
                                       &Impl::log3);
    if (!I.c)
      throw FmuError("FMU " + m.path() + ": fmi3InstantiateModelExchange failed" +
                     (I.log[0] ? std::string(" (") + I.log + ")" : ""));
    for (const auto& p : setup_->parameters) {
      const fmi3ValueReference vr = m.variables()[p.var].vr;
      check("fmi3SetFloat64 (parameters)", a.set_float64(I.c, &vr, 1, p.values.data(), p.values.size()));
    }
    check("fmi3EnterInitializationMode", a.enter_initialization_mode(I.c, false, 0.0, 0.0, false, 0.0));
    check("fmi3ExitInitializationMode", a.exit_initialization_mode(I.c));
    I.initialised = true;
    bool update = true, terminate = false, nominals = false, values = false, next_defined = false;
    double next = 0;
    for (int it = 0; update && it < 1000; ++it) {
      check("fmi3UpdateDiscreteStates",
            a.update_discrete_states(I.c, &update, &terminate, &nominals, &values, &next_defined, &next));
      if (terminate) throw FmuError("FMU " + m.path() + ": terminated during initialisation");
    }
    if (next_defined)
      throw FmuError("FMU " + m.path() + ": it schedules a time event (at t = " + std::to_string(next) +
                     " s); hybridsim does not handle FMU events");
    check("fmi3EnterContinuousTimeMode", a.enter_continuous_time_mode(I.c));
    std::size_t n = 0;
    check("fmi3GetNumberOfContinuousStates", a.get_number_of_continuous_states(I.c, &n));
    if (n != nx_)
      throw FmuError("FMU " + m.path() + ": it reports " + std::to_string(n) +
                     " continuous states, its modelDescription.xml " + std::to_string(nx_));
    if (nx_) check("fmi3GetContinuousStates", a.get_continuous_states(I.c, x_init_.data(), nx_));
  }
}

FmuInstance::~FmuInstance() {
  Impl& I = *impl_;
  if (!I.c) return;
  if (!I.v3) {
    if (I.initialised) I.bin->fmi2.terminate(I.c);
    I.bin->fmi2.free_instance(I.c);
  } else {
    if (I.initialised) I.bin->fmi3.terminate(I.c);
    I.bin->fmi3.free_instance(I.c);
  }
}

bool FmuInstance::set_states(const double* x) {
  Impl& I = *impl_;
  if (I.x_valid && std::equal(x, x + nx_, I.last_x.begin())) return true;
  std::copy(x, x + nx_, I.last_x.begin());
  I.x_valid = false;
  if (nx_ == 0) return I.x_valid = true;
  const int s = I.v3 ? static_cast<int>(I.bin->fmi3.set_continuous_states(I.c, x, nx_))
                     : static_cast<int>(I.bin->fmi2.set_continuous_states(I.c, x, nx_));
  if (!fail(I.v3 ? "fmi3SetContinuousStates" : "fmi2SetContinuousStates", s)) return false;
  return I.x_valid = true;
}

bool FmuInstance::set_inputs(const double* u, double f) {
  Impl& I = *impl_;
  bool same = I.inputs_sent;
  for (std::size_t j = 0; j < I.u_pos.size(); ++j) {
    if (I.u_pos[j] == kNoInput) continue;
    same = same && I.in_values[I.u_pos[j]] == u[j];
    I.in_values[I.u_pos[j]] = u[j];
  }
  if (I.f_pos >= 0) {
    same = same && I.in_values[static_cast<std::size_t>(I.f_pos)] == f;
    I.in_values[static_cast<std::size_t>(I.f_pos)] = f;
  }
  if (same || I.in_vrs.empty()) return true;
  // Changed inputs invalidate nothing of ours, but a later failure must resend them.
  I.inputs_sent = false;
  const int s =
      I.v3
          ? static_cast<int>(I.bin->fmi3.set_float64(I.c, I.in_vrs.data(), I.in_vrs.size(),
                                                     I.in_values.data(), I.in_values.size()))
          : static_cast<int>(I.bin->fmi2.set_real(I.c, I.in_vrs.data(), I.in_vrs.size(), I.in_values.data()));
  if (!fail(I.v3 ? "fmi3SetFloat64 (inputs)" : "fmi2SetReal (inputs)", s)) return false;
  I.inputs_sent = true;
  return true;
}

bool FmuInstance::derivatives(double t, const double* x, const double* u, double f, double* xdot) {
  Impl& I = *impl_;
  if (!I.t_valid || I.last_t != t) {
    const int s = I.v3 ? static_cast<int>(I.bin->fmi3.set_time(I.c, t))
                       : static_cast<int>(I.bin->fmi2.set_time(I.c, t));
    if (!fail(I.v3 ? "fmi3SetTime" : "fmi2SetTime", s)) return false;
    I.last_t = t;
    I.t_valid = true;
  }
  if (!set_inputs(u, f) || !set_states(x)) return false;
  if (nx_ == 0) return true;
  const int s = I.v3 ? static_cast<int>(I.bin->fmi3.get_continuous_state_derivatives(I.c, xdot, nx_))
                     : static_cast<int>(I.bin->fmi2.get_derivatives(I.c, xdot, nx_));
  return fail(I.v3 ? "fmi3GetContinuousStateDerivatives" : "fmi2GetDerivatives", s);
}

bool FmuInstance::value(const FmuElement& e, const double* x, double& v) {
  Impl& I = *impl_;
  if (!set_states(x)) return false;
  const FmuVariable& var = setup_->model->variables()[e.var];
  const std::uint32_t vr = var.vr;
  const int s = I.v3 ? static_cast<int>(I.bin->fmi3.get_float64(I.c, &vr, 1, I.read_buf.data(), var.size()))
                     : static_cast<int>(I.bin->fmi2.get_real(I.c, &vr, 1, I.read_buf.data()));
  if (!fail(I.v3 ? "fmi3GetFloat64" : "fmi2GetReal", s)) return false;
  v = I.read_buf[e.offset];
  return true;
}

bool FmuInstance::channel(std::size_t k, const double* x, double& v) {
  return value(setup_->channels[k], x, v);
}

}  // namespace hybridsim::fmi
