# mimic-cyclone-subscriber: an example external subscriber built with Eclipse Cyclone DDS (Debian's
# cyclonedds-dev 0.10 and cyclonedds-tools for idlc), from the same idl/*.idl files as mimic's Fast DDS
# types. It links no mimic library: only Cyclone's ddsc and the C types idlc generates here.
find_package(CycloneDDS CONFIG QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "Cyclone DDS not found: mimic-cyclone-subscriber is not built (Debian: cyclonedds-dev cyclonedds-tools)")
  return()
endif()

file(GLOB mimic_idl_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/idl/*.idl)
idlc_generate(TARGET mimic_cyclone_types FILES ${mimic_idl_files} INCLUDES ${CMAKE_SOURCE_DIR}/idl)
# generated code is not ours to keep warning-free
get_target_property(generated mimic_cyclone_types INTERFACE_SOURCES)
set_source_files_properties(${generated} PROPERTIES COMPILE_OPTIONS "-w")

add_executable(mimic-cyclone-subscriber main.cc)
target_link_libraries(mimic-cyclone-subscriber PRIVATE mimic_cyclone_types CycloneDDS::ddsc)
set_target_properties(mimic-cyclone-subscriber PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
