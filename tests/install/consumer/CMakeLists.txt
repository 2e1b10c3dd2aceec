# A project of someone else's that uses an installed mimic: find_package(mimic), then link its
# libraries. Built by tests/install/install_test.sh against an installed tree only.
cmake_minimum_required(VERSION 3.25)
project(mimic_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(mimic 0.1 REQUIRED)
add_executable(mimic-consumer main.cc)
target_link_libraries(mimic-consumer PRIVATE mimic::sim mimic::nodes)
install(TARGETS mimic-consumer RUNTIME DESTINATION bin)
