# Integration tests: they start real mimic processes (and, for interop, programs of other DDS
# vendors). Every *_test.cc is one gtest executable linked with mimic_nodes; every *_test.sh is a
# shell test run as `bash <script> <build dir> <domain>` (exit 77: skipped). DDS domains: 80-119 for
# the tools' tests (dashboard, recorder, Cyclone interop: listed below), 120-139 for the pipeline
# tests, so that ctest may run them beside the node tests (40-79).
file(GLOB integration_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${integration_tests})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mimic_nodes GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MIMIC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# The Cyclone DDS programs the interop test starts (tools/cyclone_subscriber/).
if(TARGET cyclone_interop_test AND TARGET mimic-cyclone-subscriber)
  target_compile_definitions(cyclone_interop_test PRIVATE
    MIMIC_CYCLONE_SUBSCRIBER="$<TARGET_FILE:mimic-cyclone-subscriber>")
  add_dependencies(cyclone_interop_test mimic-cyclone-subscriber)
  # Cyclone's DDS Security plugins (Debian keeps them in the library's private directory)
  find_file(MIMIC_CYCLONE_AUTH_PLUGIN libdds_security_auth.so
    PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
    NO_DEFAULT_PATH)
  if(MIMIC_CYCLONE_AUTH_PLUGIN)
    get_filename_component(plugins ${MIMIC_CYCLONE_AUTH_PLUGIN} DIRECTORY)
    target_compile_definitions(cyclone_interop_test PRIVATE MIMIC_CYCLONE_SECURITY_PLUGINS="${plugins}")
  endif()
endif()

# Shell tests and their domains; each names the executables it needs in <build>/bin.
set(shell_tests
  "dashboard_tmux_test.sh|90|mimic-dashboard,mimic-plant,mimic-limiter,mimic-ik,mimic-replayer"
  "record_report_test.sh|91|mimic-record,mimic-report,mimic-fidelity,mimic-plant,mimic-limiter,mimic-ik,mimic-replayer"
  "launch_test.sh|92|mimic-plant,mimic-limiter,mimic-ik,mimic-replayer,mimic-concat"
  "supervision_test.sh|93|mimic-plant,mimic-limiter,mimic-ik,mimic-replayer,mimic-record,mimic-report"
  "multihost_test.sh|94|mimic-plant,mimic-limiter,mimic-ik,mimic-replayer,mimic-record,mimic-report"
  "peers_test.sh|95|mimic-record")
foreach(entry ${shell_tests})
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 script)
  list(GET fields 1 domain)
  list(GET fields 2 needs)
  string(REPLACE "," ";" needs "${needs}")
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${script})
    continue()
  endif()
  set(have_all TRUE)
  foreach(exe ${needs})
    if(NOT TARGET ${exe})
      set(have_all FALSE)
    endif()
  endforeach()
  if(NOT have_all)
    continue()
  endif()
  string(REGEX REPLACE "_test\\.sh$" "" name ${script})
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR} ${domain})
  set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()

# The DDS Security test starts mimic-plant.
if(TARGET security_test AND TARGET mimic-plant)
  add_dependencies(security_test mimic-plant)
endif()
