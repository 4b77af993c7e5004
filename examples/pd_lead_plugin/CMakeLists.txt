# An example law plugin: PD/lead (controller/pd_lead.hpp) against controller/law_plugin_api.hpp.
# Built by the project's CMake (add_subdirectory) into build/examples/pd_lead_plugin/libpd_lead_plugin.so;
# it needs only the interface header and common/'s plain-struct headers it includes.
add_library(pd_lead_plugin MODULE pd_lead_plugin.cpp)
target_include_directories(pd_lead_plugin PRIVATE ${CMAKE_SOURCE_DIR})
set_target_properties(pd_lead_plugin PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
