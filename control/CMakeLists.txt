# ijpf::control: Algorithm 2 (the path follower), the goal paths and the error metrics. Eigen
# only: the same code runs on the twin and on the real hand.
add_library(ijpf_control src/follower.cc src/metrics.cc src/path.cc)
add_library(ijpf::control ALIAS ijpf_control)
set_target_properties(ijpf_control PROPERTIES EXPORT_NAME control POSITION_INDEPENDENT_CODE ON)
target_include_directories(ijpf_control
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ijpf_control PUBLIC Eigen3::Eigen PRIVATE ijpf_options)
install(TARGETS ijpf_control EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
