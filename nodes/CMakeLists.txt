# mimic_nodes: the DDS helper layer (participants from XML profiles, typed writers and readers,
# hand-over buffers, clocks, stop signals, status line, flags) and the node classes. Every
# nodes/<name>_main.cc is the main() of an executable mimic-<name> (underscores become dashes) in
# <build>/bin, linked with mimic_nodes. The plant needs sim/ (MuJoCo): without it, plant_* is left out.
file(GLOB node_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
file(GLOB node_mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_main.cc)
list(REMOVE_ITEM node_sources ${node_mains})
if(NOT TARGET mimic_sim)
  list(FILTER node_sources EXCLUDE REGEX "/plant_[^/]*\\.cc$")
  list(FILTER node_mains EXCLUDE REGEX "/plant_[^/]*\\.cc$")
endif()

add_library(mimic_nodes STATIC ${node_sources})
set_target_properties(mimic_nodes PROPERTIES EXPORT_NAME nodes)
target_link_libraries(mimic_nodes PUBLIC mimic_core mimic_idl fastrtps fastcdr)
if(TARGET mimic_sim)
  target_link_libraries(mimic_nodes PUBLIC mimic_sim)
endif()

foreach(src ${node_mains})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_main$" "" stem ${stem})
  string(REPLACE "_" "-" exe "mimic-${stem}")
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE mimic_nodes)
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS ${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
