hybridsim_layer(theory SOURCES closed_forms.cpp paper_reference.cpp theory.cpp)
