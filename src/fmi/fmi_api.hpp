#pragma once
// The C calls of FMI 2.0 and FMI 3.0 Model Exchange that hybridsim makes, declared from
// the published standards (fmi-standard.org: FMI 2.0.4 section 2.1 and 3.2; FMI 3.0.1
// section 2.2 and 3.2), and the table of them one loaded binary exports.
#include <cstdarg>
#include <cstddef>
#include <cstdint>

namespace hybridsim::fmi {

// ---- FMI 2.0 ----
using fmi2Component = void*;
using fmi2ComponentEnvironment = void*;
using fmi2ValueReference = unsigned int;
using fmi2Real = double;
using fmi2Integer = int;
using fmi2Boolean = int;
using fmi2String = const char*;
enum fmi2Status { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending };
enum fmi2Type { fmi2ModelExchange, fmi2CoSimulation };

struct fmi2CallbackFunctions {
  void (*logger)(fmi2ComponentEnvironment, fmi2String instance_name, fmi2Status, fmi2String category,
                 fmi2String message, ...);
  void* (*allocateMemory)(std::size_t nobj, std::size_t size);
  void (*freeMemory)(void* obj);
  void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
  fmi2ComponentEnvironment componentEnvironment;
};

struct fmi2EventInfo {
  fmi2Boolean newDiscreteStatesNeeded;
  fmi2Boolean terminateSimulation;
  fmi2Boolean nominalsOfContinuousStatesChanged;
  fmi2Boolean valuesOfContinuousStatesChanged;
  fmi2Boolean nextEventTimeDefined;
  fmi2Real nextEventTime;
};

struct Fmi2Api {
  fmi2Component (*instantiate)(fmi2String, fmi2Type, fmi2String guid, fmi2String resource_location,
                               const fmi2CallbackFunctions*, fmi2Boolean visible, fmi2Boolean logging_on);
  void (*free_instance)(fmi2Component);
  fmi2Status (*setup_experiment)(fmi2Component, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                                 fmi2Real start_time, fmi2Boolean stop_time_defined, fmi2Real stop_time);
  fmi2Status (*enter_initialization_mode)(fmi2Component);
  fmi2Status (*exit_initialization_mode)(fmi2Component);
  fmi2Status (*terminate)(fmi2Component);
  fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Real[]);
  fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2Real[]);
  fmi2Status (*new_discrete_states)(fmi2Component, fmi2EventInfo*);
  fmi2Status (*enter_continuous_time_mode)(fmi2Component);
  fmi2Status (*set_time)(fmi2Component, fmi2Real);
  fmi2Status (*set_continuous_states)(fmi2Component, const fmi2Real[], std::size_t);
  fmi2Status (*get_derivatives)(fmi2Component, fmi2Real[], std::size_t);
  fmi2Status (*get_continuous_states)(fmi2Component, fmi2Real[], std::size_t);
  // Optional (providesDirectionalDerivative): null when not exported.
  fmi2Status (*get_directional_derivative)(fmi2Component, const fmi2ValueReference[], std::size_t,
                                           const fmi2ValueReference[], std::size_t, const fmi2Real[],
                                           fmi2Real[]);
};

// ---- FMI 3.0 ----
using fmi3Instance = void*;
using fmi3InstanceEnvironment = void*;
using fmi3ValueReference = std::uint32_t;
using fmi3Float64 = double;
using fmi3Boolean = bool;
using fmi3String = const char*;
enum fmi3Status { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal };
using fmi3LogMessageCallback = void (*)(fmi3InstanceEnvironment, fmi3Status, fmi3String category,
                                        fmi3String message);

struct Fmi3Api {
  fmi3Instance (*instantiate_model_exchange)(fmi3String name, fmi3String token, fmi3String resource_path,
                                             fmi3Boolean visible, fmi3Boolean logging_on,
                                             fmi3InstanceEnvironment, fmi3LogMessageCallback);
  void (*free_instance)(fmi3Instance);
  fmi3Status (*enter_initialization_mode)(fmi3Instance, fmi3Boolean tolerance_defined, fmi3Float64 tolerance,
                                          fmi3Float64 start_time, fmi3Boolean stop_time_defined,
                                          fmi3Float64 stop_time);
  fmi3Status (*exit_initialization_mode)(fmi3Instance);
  fmi3Status (*terminate)(fmi3Instance);
  fmi3Status (*get_float64)(fmi3Instance, const fmi3ValueReference[], std::size_t, fmi3Float64[],
                            std::size_t);
  fmi3Status (*set_float64)(fmi3Instance, const fmi3ValueReference[], std::size_t, const fmi3Float64[],
                            std::size_t);
  fmi3Status (*update_discrete_states)(fmi3Instance, fmi3Boolean* discrete_states_need_update,
                                       fmi3Boolean* terminate_simulation, fmi3Boolean* nominals_changed,
                                       fmi3Boolean* values_changed, fmi3Boolean* next_event_time_defined,
                                       fmi3Float64* next_event_time);
  fmi3Status (*enter_continuous_time_mode)(fmi3Instance);
  fmi3Status (*set_time)(fmi3Instance, fmi3Float64);
  fmi3Status (*set_continuous_states)(fmi3Instance, const fmi3Float64[], std::size_t);
  fmi3Status (*get_continuous_state_derivatives)(fmi3Instance, fmi3Float64[], std::size_t);
  fmi3Status (*get_continuous_states)(fmi3Instance, fmi3Float64[], std::size_t);
  fmi3Status (*get_number_of_continuous_states)(fmi3Instance, std::size_t*);
  // Optional (providesDirectionalDerivatives): null when not exported.
  fmi3Status (*get_directional_derivative)(fmi3Instance, const fmi3ValueReference[], std::size_t,
                                           const fmi3ValueReference[], std::size_t, const fmi3Float64[],
                                           std::size_t, fmi3Float64[], std::size_t);
};

/// A loaded binary: its dlopen handle and the calls of its FMI version.
struct FmuBinary {
  void* handle = nullptr;
  Fmi2Api fmi2{};
  Fmi3Api fmi3{};
  ~FmuBinary();
};

}  // namespace hybridsim::fmi
