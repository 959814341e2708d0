hybridsim_layer(study SOURCES loop_run.cpp prepared_loop.cpp study_report.cpp)
