hybridsim_layer(analysis SOURCES frame_rate.cpp loop_frame_rate.cpp loop_modes.cpp measurement.cpp mode_fit.cpp sweep.cpp)
