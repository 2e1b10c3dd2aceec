# Tests mirror the source tree: tests/core/** link mimic_core only (core must test without DDS or
# MuJoCo); tests/sim/** link mimic_sim; tests/nodes/** and tests/integration/** link the node
# libraries. Every *_test.cc is one executable; its tests are discovered into ctest.
include(GoogleTest)

# Test-only paths: the source tree (fixtures next to the code) and the shared real recordings.
add_compile_definitions(MIMIC_SOURCE_DIR="${CMAKE_SOURCE_DIR}" MIMIC_SHARED_DATA_DIR="${MIMIC_SHARED_DATA_DIR}")

function(mimic_add_tests dir)
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE MIMIC_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
  endforeach()
endfunction()

mimic_add_tests(core mimic_core)
if(TARGET mimic_sim)
  mimic_add_tests(sim mimic_sim)
endif()
if(TARGET mimic_nodes)
  mimic_add_tests(tools mimic_nodes)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/CMakeLists.txt)
  add_subdirectory(nodes)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# Benchmarks: Google Benchmark programs, run on demand (tools/mimic bench), never by ctest.
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_benchmark.cc)
foreach(src ${benches})
  get_filename_component(name ${src} NAME_WE)
  # dds_*, limiter_*: the nodes' layer (left out of a build without it)
  if(name MATCHES "^(dds|limiter)_" AND NOT TARGET mimic_nodes)
    continue()
  endif()
  add_executable(${name} ${src})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bench)
  if(name MATCHES "^(dds|limiter)_")
    target_link_libraries(${name} PRIVATE mimic_nodes benchmark::benchmark)
  elseif(TARGET mimic_sim)
    target_link_libraries(${name} PRIVATE mimic_sim benchmark::benchmark)
  else()
    target_link_libraries(${name} PRIVATE mimic_core benchmark::benchmark)
  endif()
endforeach()

# tools/security/make_certs.sh keeps what it made and signs again what changed.
add_test(NAME make_certs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/make_certs_test.sh)
set_tests_properties(make_certs PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)

# The install tree and a project built against it (tests/install): needs the whole build installed.
if(TARGET mimic_nodes AND TARGET mimic_sim)
  add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(install PROPERTIES LABELS integration TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
if(TARGET mimic_nodes AND TARGET mimic_sim)
  add_test(NAME package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/package_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(package PROPERTIES LABELS integration TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
