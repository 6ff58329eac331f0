# ijpf::hal: the camera model and the AprilTag tracker of the POM (one piece of code for the
# rendered and the captured camera), the Hand interface; the Dynamixel backend in dynamixel/.
add_library(ijpf_hal src/camera.cc src/hand.cc src/profile.cc src/stop.cc src/tracker.cc src/video.cc)
add_library(ijpf::hal ALIAS ijpf_hal)
set_target_properties(ijpf_hal PROPERTIES EXPORT_NAME hal POSITION_INDEPENDENT_CODE ON)
target_include_directories(ijpf_hal
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ijpf_hal
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE apriltag::apriltag opencv_imgproc opencv_calib3d PkgConfig::LIBAV yaml-cpp ijpf_options)
install(TARGETS ijpf_hal EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_subdirectory(dynamixel)
