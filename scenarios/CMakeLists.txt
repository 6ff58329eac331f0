# ijpf::scenarios: the experiment as a library (scenario and hardware files, the backend made from
# a scenario, the identify and follow stages over hal::Hand, the recorders of a run's outputs),
# and the `ijpf` command over it (cli/).
add_library(ijpf_scenarios src/backend.cc src/experiment.cc src/hardware.cc src/loop.cc src/openhand.cc src/output.cc src/process.cc src/recorders.cc
                           src/report.cc src/scenario.cc src/sweep.cc src/twin_server.cc src/yaml_reader.cc)
add_library(ijpf::scenarios ALIAS ijpf_scenarios)
set_target_properties(ijpf_scenarios PROPERTIES EXPORT_NAME scenarios POSITION_INDEPENDENT_CODE ON)
target_include_directories(ijpf_scenarios
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ijpf_scenarios
  PUBLIC ijpf::control ijpf::filter ijpf::hal ijpf::dynamixel ijpf::sim nlohmann_json::nlohmann_json opencv_core
  PRIVATE yaml-cpp opencv_imgcodecs opencv_imgproc PkgConfig::HTTPLIB ijpf_options)
# Where scenario files' relative names fall back to (scenario.h, repository_root()).
target_compile_definitions(ijpf_scenarios PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS ijpf_scenarios EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_executable(ijpf cli/main.cc cli/bench_camera.cc cli/bench_filter.cc cli/bench_twin.cc cli/prior_cmd.cc
                    cli/run_cmd.cc cli/servo_cmd.cc cli/table2_cmd.cc cli/bench_soak.cc cli/bench_run.cc cli/twin_server_cmd.cc cli/bench_hil.cc cli/sweep_cmd.cc)
target_link_libraries(ijpf PRIVATE ijpf::scenarios ijpf::filter ijpf::control ijpf::hal ijpf::dynamixel ijpf::sim yaml-cpp
                                   opencv_imgcodecs opencv_imgproc CLI11::CLI11 nlohmann_json::nlohmann_json ijpf_options)
install(TARGETS ijpf EXPORT ijpfTargets)
