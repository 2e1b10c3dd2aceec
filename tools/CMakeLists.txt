# Command-line tools: every tools/<name>.cc is an executable mimic-<name> (underscores become
# dashes), linked with every mimic library this build has.
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
set(tool_libs mimic_core)
foreach(lib mimic_sim mimic_nodes)
  if(TARGET ${lib})
    list(APPEND tool_libs ${lib})
  endif()
endforeach()
foreach(src ${tool_sources})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "_" "-" exe "mimic-${stem}")
  # mimic-render draws DB offscreen through EGL or OSMesa, loaded at run time (dlopen): it needs
  # their headers (libegl-dev, libosmesa6-dev) to build, not the libraries to start; left out without
  if(exe STREQUAL "mimic-render")
    find_path(MIMIC_OSMESA_INCLUDE_DIR GL/osmesa.h)
    find_path(MIMIC_EGL_INCLUDE_DIR EGL/eglext.h)
    if(NOT MIMIC_OSMESA_INCLUDE_DIR OR NOT MIMIC_EGL_INCLUDE_DIR OR NOT TARGET mimic_sim OR NOT TARGET mimic_nodes)
      message(STATUS "mimic-render not built: it needs the OSMesa and EGL headers (libosmesa6-dev, libegl-dev), mimic_sim and mimic_nodes")
      continue()
    endif()
  endif()
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE ${tool_libs})
  if(exe STREQUAL "mimic-render")
    find_package(Threads REQUIRED)
    target_include_directories(${exe} PRIVATE ${MIMIC_OSMESA_INCLUDE_DIR} ${MIMIC_EGL_INCLUDE_DIR})
    target_link_libraries(${exe} PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
  endif()
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS ${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()

# The bundled default clip: the synthetic performer's trials, generated at build time.
set(MIMIC_SYNTHETIC_DIR ${CMAKE_BINARY_DIR}/data/synthetic)
set(synthetic_outputs ${MIMIC_SYNTHETIC_DIR}/zero.c3d ${MIMIC_SYNTHETIC_DIR}/tpose.c3d
    ${MIMIC_SYNTHETIC_DIR}/rom.c3d ${MIMIC_SYNTHETIC_DIR}/dance.c3d ${MIMIC_SYNTHETIC_DIR}/truth.yaml)
add_custom_command(OUTPUT ${synthetic_outputs}
  COMMAND mimic-synth --out ${MIMIC_SYNTHETIC_DIR}
  DEPENDS mimic-synth ${CMAKE_SOURCE_DIR}/sim/db/db.urdf ${CMAKE_SOURCE_DIR}/sim/db/limits.yaml
  COMMENT "Generating the synthetic performer's trials in ${MIMIC_SYNTHETIC_DIR}")
add_custom_target(synthetic_data ALL DEPENDS ${synthetic_outputs})

# The bundled performer model: the synthetic performer calibrated from its own zero and ROM trials
# (what a user does with a new performer), so the pipeline runs on an estimated model, not the truth.
add_custom_command(OUTPUT ${MIMIC_SYNTHETIC_DIR}/performer.yaml
  COMMAND mimic-calibrate --markerset synthetic --zero ${MIMIC_SYNTHETIC_DIR}/zero.c3d
          --rom ${MIMIC_SYNTHETIC_DIR}/rom.c3d --out ${MIMIC_SYNTHETIC_DIR}/performer.yaml > ${MIMIC_SYNTHETIC_DIR}/calibration.txt 2>&1
  DEPENDS mimic-calibrate ${synthetic_outputs}
  COMMENT "Calibrating the synthetic performer into ${MIMIC_SYNTHETIC_DIR}/performer.yaml")
add_custom_target(synthetic_model ALL DEPENDS ${MIMIC_SYNTHETIC_DIR}/performer.yaml)

# An external subscriber built with Eclipse Cyclone DDS instead of Fast DDS (built when Cyclone is
# installed).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_subscriber/CMakeLists.txt)
  add_subdirectory(cyclone_subscriber)
endif()
