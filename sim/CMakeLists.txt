# ijpf::sim: the hand description (urdfdom + ijpf's tendon extension), the Bullet world and the
# OSMesa renderer of the palm camera.
# Bullet's types stay inside this folder.
find_path(TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(TINYXML_LIBRARY tinyxml REQUIRED)

add_library(ijpf_sim src/cone_friction_solver.cc src/convex_union_shape.cc src/grasp.cc src/hand_model.cc src/kinematic_prior.cc src/hand_world.cc src/renderer.cc src/palm_path.cc src/sim_hand.cc src/twin_jacobian.cc)
add_library(ijpf::sim ALIAS ijpf_sim)
set_target_properties(ijpf_sim PROPERTIES EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON)
target_include_directories(ijpf_sim
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${TINYXML_INCLUDE_DIR})
target_link_libraries(ijpf_sim
  PUBLIC Eigen3::Eigen ijpf::hal ijpf::filter opencv_core
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::BULLET64 PkgConfig::OSMESA apriltag::apriltag opencv_imgproc urdfdom::urdfdom_model ${TINYXML_LIBRARY} ijpf_options)
install(TARGETS ijpf_sim EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(IJPF_BULLET_SINGLE)
  target_compile_definitions(ijpf_sim PRIVATE IJPF_BULLET_SINGLE)
endif()
