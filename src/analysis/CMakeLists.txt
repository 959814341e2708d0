hybridsim_layer(analysis SOURCES frame_rate.cpp measurement.cpp mode_fit.cpp sweep.cpp)
