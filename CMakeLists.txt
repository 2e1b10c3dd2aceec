cmake_minimum_required(VERSION 3.25)
project(mimic VERSION 0.1.0 LANGUAGES C CXX)

# Layers (DESIGN section 2): core knows no DDS and no MuJoCo; sim adds MuJoCo and OMPL;
# idl and nodes add Fast DDS; tools and tests may use anything. The links below enforce it.
option(MIMIC_WITH_SIM "Build sim/ (MuJoCo, OMPL)" ON)
option(MIMIC_WITH_DDS "Build idl/ and nodes/ (Fast DDS)" ON)
option(MIMIC_BUILD_TESTS "Build tests/ and tests/bench/" ON)
set(MIMIC_SANITIZE "" CACHE STRING "Sanitizer to build with (address, undefined, or empty)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ccache, when installed, makes rebuilds of a fresh tree cheap (it changes nothing else).
find_program(MIMIC_CCACHE ccache)
if(MIMIC_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER "${MIMIC_CCACHE}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${MIMIC_CCACHE}")
endif()

add_compile_options(-Wall -Wextra)
if(MIMIC_SANITIZE)
  add_compile_options(-fsanitize=${MIMIC_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MIMIC_SANITIZE})
endif()

# Where the repository and the shared real recordings are, for tests and tools.
set(MIMIC_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of real motion-capture recordings (tests skip when absent)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)

add_subdirectory(core)
if(MIMIC_WITH_SIM)
  # Debian's mujocoConfig.cmake names include folders of packages mimic does not need
  # (libqhull_r); take the library and headers directly.
  find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
  add_library(mimic_mujoco INTERFACE)
  target_link_libraries(mimic_mujoco INTERFACE ${MUJOCO_LIBRARY})
  target_include_directories(mimic_mujoco SYSTEM INTERFACE ${MUJOCO_INCLUDE_DIR})
  # omplConfig.cmake appends Boost libraries as link inputs that only their -dev packages ship;
  # libompl.so carries its own dependencies, so link it alone.
  find_package(ompl REQUIRED)
  find_library(MIMIC_OMPL_LIBRARY NAMES ompl REQUIRED)
  add_library(mimic_ompl INTERFACE)
  target_link_libraries(mimic_ompl INTERFACE ${MIMIC_OMPL_LIBRARY})
  target_include_directories(mimic_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  add_subdirectory(sim)
endif()
if(MIMIC_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  foreach(dir idl nodes)
    if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()

include(cmake/install.cmake)

if(MIMIC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
