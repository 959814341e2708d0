hybridsim_layer(digital SOURCES converters.cpp digital_computer.cpp)
