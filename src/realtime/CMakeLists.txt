hybridsim_layer(realtime SOURCES realtime_runner.cpp timing_stats.cpp)
