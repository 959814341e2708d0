hybridsim_layer(emulator SOURCES emulator.cpp)
