hybridsim_layer(realtime SOURCES realtime_runner.cpp thread_setup.cpp timing_stats.cpp)
