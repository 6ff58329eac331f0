# The `ijpf` command.
add_executable(ijpf main.cc bench_camera.cc bench_filter.cc bench_twin.cc prior_cmd.cc)
target_link_libraries(ijpf PRIVATE ijpf::filter ijpf::hal ijpf::sim CLI11::CLI11 nlohmann_json::nlohmann_json
                                   ijpf_options)
install(TARGETS ijpf EXPORT ijpfTargets)
