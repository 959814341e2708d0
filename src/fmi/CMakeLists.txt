# FMUs as analog plants: libzip unpacks the archive, pugixml reads modelDescription.xml, the
# binary is loaded with dlopen (Debian libzip-dev, libpugixml-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(PUGIXML REQUIRED IMPORTED_TARGET pugixml)

hybridsim_layer(fmi
  SOURCES fmu_archive.cpp fmu_instance.cpp fmu_model.cpp model_description.cpp
  PRIVATE_LIBS PkgConfig::LIBZIP PkgConfig::PUGIXML ${CMAKE_DL_LIBS})
