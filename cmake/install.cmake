# cmake --install: the executables (bin/), the libraries with an export set (lib/, find_package(mimic)
# gives mimic::core, mimic::sim, mimic::idl, mimic::nodes), the headers under include/mimic/, and the
# run-time resources under share/mimic/ in the source tree's layout (core/resources finds them there,
# relative to an installed executable, or through $MIMIC_RESOURCE_DIR).
include(CMakePackageConfigHelpers)

set(mimic_libraries mimic_core)
foreach(lib mimic_mujoco mimic_ompl mimic_sim mimic_idl mimic_nodes)
  if(TARGET ${lib})
    list(APPEND mimic_libraries ${lib})
  endif()
endforeach()
install(TARGETS ${mimic_libraries} EXPORT mimicTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mimic)
install(EXPORT mimicTargets NAMESPACE mimic:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mimic)

# headers, by layer (tools/ and tests/ are not a library)
foreach(dir core sim nodes)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir})
    install(DIRECTORY ${CMAKE_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mimic/${dir}
      FILES_MATCHING PATTERN "*.h")
  endif()
endforeach()

# resources (core/resources/resource_path.h names them by these relative paths)
set(mimic_share ${CMAKE_INSTALL_DATADIR}/mimic)
install(FILES ${CMAKE_SOURCE_DIR}/sim/db/db.urdf ${CMAKE_SOURCE_DIR}/sim/db/limits.yaml
  DESTINATION ${mimic_share}/sim/db)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/nodes/qos/ DESTINATION ${mimic_share}/nodes/qos FILES_MATCHING PATTERN "*.xml")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/core/markersets/ DESTINATION ${mimic_share}/core/markersets
  FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/idl/ DESTINATION ${mimic_share}/idl FILES_MATCHING PATTERN "*.idl")
file(GLOB mimic_scripts ${CMAKE_SOURCE_DIR}/tools/*.py)
install(PROGRAMS ${mimic_scripts} DESTINATION ${mimic_share}/tools)

set(MIMIC_WITH_SIM_INSTALLED ${MIMIC_WITH_SIM})
set(MIMIC_WITH_DDS_INSTALLED ${MIMIC_WITH_DDS})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/mimicConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cmake/mimicConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mimic
  PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/mimicConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/mimicConfig.cmake ${CMAKE_BINARY_DIR}/cmake/mimicConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mimic)

# CPack: a Debian package of the install tree (tools/mimic package). Its run-time dependencies are
# the Debian packages of the shared libraries the executables link (dpkg-shlibdeps), plus python3
# with matplotlib for the report's plots.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mimic)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "mimic developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "Optical motion capture to humanoid robot motion over DDS (Ude, Man, Riley, Atkeson)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-matplotlib, python3-yaml")
# mimic-render loads its offscreen GL at run time (EGL or OSMesa) and runs ffmpeg
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "ffmpeg, libosmesa6, libegl1, libegl-mesa0")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libeigen3-dev, libceres-dev, libfastrtps-dev, libmujoco-dev, libompl-dev")
include(CPack)
