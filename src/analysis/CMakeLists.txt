hybridsim_layer(analysis SOURCES frame_rate.cpp loop_frame_rate.cpp loop_modes.cpp loop_sweep.cpp measurement.cpp mode_fit.cpp sweep.cpp)
