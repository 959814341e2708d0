hybridsim_layer(realtime SOURCES plant_runner.cpp realtime_runner.cpp thread_setup.cpp timing_stats.cpp)
