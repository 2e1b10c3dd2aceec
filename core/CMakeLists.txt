# mimic_core: kinematic model, calibration, IK, joint limits, capture-file readers, OPTOTRAK timing,
# latency statistics. No DDS, no MuJoCo (DESIGN section 2).
file(GLOB_RECURSE mimic_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mimic_core STATIC ${mimic_core_sources})
target_include_directories(mimic_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:include/mimic>)
target_link_libraries(mimic_core PUBLIC Eigen3::Eigen Ceres::ceres yaml-cpp urdfdom::urdfdom_model
  PRIVATE tinyxml2::tinyxml2)
# The source tree is named in one file only (core/resources: the last fallback for resources).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/resources/resource_path.cc PROPERTIES
  COMPILE_DEFINITIONS "MIMIC_BUILD_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\";MIMIC_INSTALL_RESOURCE_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/mimic\"")
set_target_properties(mimic_core PROPERTIES EXPORT_NAME core)
