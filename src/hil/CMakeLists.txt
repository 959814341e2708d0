hybridsim_layer(hil SOURCES digital_side.cpp lcm_link.cpp)
