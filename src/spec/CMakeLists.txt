# muparser (Debian libmuparser-dev) evaluates a loop file's equations.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)

hybridsim_layer(spec
  SOURCES builtin_loop.cpp equations.cpp frame_schedule.cpp input_file.cpp json_keys.cpp linearise.cpp loop_digest.cpp
          distinct_files.cpp loop_file.cpp loop_file_fmu.cpp strict_json.cpp
          loop_file_settings.cpp loop_settings.cpp loop_spec.cpp table.cpp table_io.cpp units.cpp
  PUBLIC_LIBS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_LIBS PkgConfig::MUPARSER)
