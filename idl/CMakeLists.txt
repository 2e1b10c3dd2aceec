# mimic_idl: the DDS message types of DESIGN section 7, compiled from idl/*.idl by fastddsgen at
# build time. The generated code lives in the build tree (<build>/idl/gen/idl/), never in git; code
# includes it as "idl/<name>PubSubTypes.h".
find_program(MIMIC_FASTDDSGEN fastddsgen REQUIRED)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/idl)
file(GLOB idl_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
# One fastddsgen run for all files: each file includes stamps.idl, and every run that reads it writes
# stamps.* again, so separate runs in parallel would write the same files at once.
set(generated)
foreach(idl ${idl_files})
  get_filename_component(stem ${idl} NAME_WE)
  list(APPEND generated ${gen_dir}/${stem}.h ${gen_dir}/${stem}.cxx
                        ${gen_dir}/${stem}PubSubTypes.h ${gen_dir}/${stem}PubSubTypes.cxx)
endforeach()
add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${MIMIC_FASTDDSGEN} -replace -d ${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_files}
  DEPENDS ${idl_files}
  COMMENT "fastddsgen idl/*.idl"
  VERBATIM)

# Generated code is not ours to keep warning-free; mimic's own code includes it as a system header.
set_source_files_properties(${generated} PROPERTIES COMPILE_OPTIONS "-w")
add_library(mimic_idl STATIC ${generated})
target_include_directories(mimic_idl SYSTEM PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen> $<INSTALL_INTERFACE:include/mimic>)
target_link_libraries(mimic_idl PUBLIC fastrtps fastcdr)
set_target_properties(mimic_idl PROPERTIES EXPORT_NAME idl)
# the generated headers, for code built against an installed mimic ("idl/<name>.h")
set(generated_headers ${generated})
list(FILTER generated_headers INCLUDE REGEX "\\.h$")
install(FILES ${generated_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mimic/idl)
