# Tests of nodes/: the helper layer and the node classes, with real Fast DDS participants over shared
# memory or UDP loopback. Every test uses its own DDS domain id (40-79 are reserved for tests/nodes),
# so tests that ctest runs at the same time never see each other's samples.
file(GLOB_RECURSE tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${tests})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mimic_nodes GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MIMIC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS nodes TIMEOUT 120)
  # tests that start the node executables need them built
  foreach(exe mimic-limiter mimic-plant)
    if(TARGET ${exe})
      add_dependencies(${name} ${exe})
    endif()
  endforeach()
endforeach()
