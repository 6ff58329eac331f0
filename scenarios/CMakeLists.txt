# The `ijpf` command.
add_executable(ijpf main.cc bench_camera.cc bench_filter.cc bench_twin.cc prior_cmd.cc run_cmd.cc scenario.cc)
target_link_libraries(ijpf PRIVATE ijpf::filter ijpf::control ijpf::hal ijpf::sim yaml-cpp opencv_imgcodecs opencv_imgproc CLI11::CLI11 nlohmann_json::nlohmann_json
                                   ijpf_options)
install(TARGETS ijpf EXPORT ijpfTargets)
