hybridsim_layer(analog
  SOURCES analog_model.cpp cvode_integrator.cpp exact_integrator.cpp
  PRIVATE_LIBS SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
               SUNDIALS::sunlinsoldense_shared SUNDIALS::sunnonlinsolfixedpoint_shared)
