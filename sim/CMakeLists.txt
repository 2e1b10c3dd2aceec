# mimic_sim: the DB robot in MuJoCo 2.2 (plant, PD control) and OMPL transition planning.
file(GLOB_RECURSE mimic_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mimic_sim STATIC ${mimic_sim_sources})
target_link_libraries(mimic_sim PUBLIC mimic_core mimic_mujoco mimic_ompl)
set_target_properties(mimic_sim PROPERTIES EXPORT_NAME sim)
