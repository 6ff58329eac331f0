# The `ijpf` command.
# Scenario files (YAML), a library of their own so the tests can check the validation.
add_library(ijpf_scenario STATIC hardware.cc scenario.cc yaml_reader.cc)
target_include_directories(ijpf_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ijpf_scenario PUBLIC ijpf::dynamixel PRIVATE yaml-cpp ijpf_options)

add_executable(ijpf main.cc bench_camera.cc bench_filter.cc bench_twin.cc prior_cmd.cc run_cmd.cc servo_cmd.cc)
target_link_libraries(ijpf PRIVATE ijpf_scenario ijpf::filter ijpf::control ijpf::hal ijpf::dynamixel ijpf::sim yaml-cpp opencv_imgcodecs opencv_imgproc CLI11::CLI11 nlohmann_json::nlohmann_json
                                   ijpf_options)
install(TARGETS ijpf EXPORT ijpfTargets)
