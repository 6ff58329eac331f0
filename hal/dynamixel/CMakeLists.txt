# ijpf::dynamixel: the Model O on real servos (Protocol 1.0 and 2.0 over a serial port, the USB
# camera) and the emulated servo bus on a pty that tests it. POSIX only (termios, pty).
add_library(ijpf_dynamixel src/bus.cc src/control_table.cc src/dynamixel_hand.cc src/emulator.cc src/protocol.cc
                           src/serial_port.cc)
add_library(ijpf::dynamixel ALIAS ijpf_dynamixel)
set_target_properties(ijpf_dynamixel PROPERTIES EXPORT_NAME dynamixel POSITION_INDEPENDENT_CODE ON)
target_include_directories(ijpf_dynamixel
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(ijpf_dynamixel PUBLIC ijpf::hal Threads::Threads PRIVATE opencv_videoio ijpf_options)
install(TARGETS ijpf_dynamixel EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
