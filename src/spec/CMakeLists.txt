hybridsim_layer(spec
  SOURCES builtin_loop.cpp frame_schedule.cpp input_file.cpp loop_digest.cpp loop_file.cpp loop_spec.cpp table.cpp table_io.cpp units.cpp
  PUBLIC_LIBS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
