find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: fast, no simulation.
add_executable(ijpf_filter_tests
  filter/estimator_test.cc
  filter/linear_posterior_test.cc
  filter/particle_filter_test.cc
  filter/prior_test.cc
  filter/resample_test.cc
  filter/rng_test.cc)
target_include_directories(ijpf_filter_tests PRIVATE ${PROJECT_SOURCE_DIR}/filter/src)
target_link_libraries(ijpf_filter_tests PRIVATE ijpf::filter GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_filter_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The online estimators (issue 19): a binary of their own, as it counts every malloc.
add_executable(ijpf_online_tests filter/online_test.cc)
target_link_libraries(ijpf_online_tests PRIVATE ijpf::filter GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_online_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# Algorithm 2, paths and metrics (unit).
add_executable(ijpf_control_tests control/follower_test.cc control/metrics_test.cc control/path_test.cc)
target_link_libraries(ijpf_control_tests PRIVATE ijpf::control GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_control_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Statistical acceptance trials of the estimators (100 seeded systems each).
add_executable(ijpf_filter_trials filter/trials_test.cc)
target_link_libraries(ijpf_filter_trials PRIVATE ijpf::filter GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_filter_trials PROPERTIES LABELS trials DISCOVERY_TIMEOUT 60)

# The hand description (no simulation: unit) and the Bullet twin (label sim).
add_executable(ijpf_sim_unit_tests sim/hand_model_test.cc sim/object_test.cc)
target_compile_definitions(ijpf_sim_unit_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_sim_unit_tests PRIVATE ijpf::sim GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_sim_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(ijpf_sim_tests sim/disturbance_test.cc sim/finger_statics_test.cc sim/grasp_test.cc sim/kinematic_prior_test.cc sim/palm_path_test.cc)
target_compile_definitions(ijpf_sim_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_sim_tests PRIVATE ijpf::sim ijpf::filter GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_sim_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# The twin's contact solver against Coulomb friction and Bullet's stock solver (label sim). It
# sees Bullet's types, which stay inside sim/ otherwise.
add_executable(ijpf_contact_solver_tests sim/cone_friction_solver_test.cc)
target_compile_definitions(ijpf_contact_solver_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(ijpf_contact_solver_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
target_link_libraries(ijpf_contact_solver_tests PRIVATE ijpf::sim ijpf::filter PkgConfig::BULLET64 GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_contact_solver_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# The twin's joined collision shape against GJK distances from geometry (unit: no simulation).
# It sees Bullet's types, as the contact solver's tests do.
add_executable(ijpf_bullet_shape_tests sim/convex_union_shape_test.cc)
target_compile_definitions(ijpf_bullet_shape_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(ijpf_bullet_shape_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
target_link_libraries(ijpf_bullet_shape_tests PRIVATE ijpf::sim PkgConfig::BULLET64 GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_bullet_shape_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The renderer and the tracker on rendered images (label sim: OSMesa).
add_executable(ijpf_camera_tests sim/renderer_test.cc sim/sim_hand_test.cc sim/twin_camera_test.cc sim/video_test.cc)
target_compile_definitions(ijpf_camera_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_camera_tests PRIVATE ijpf::sim ijpf::hal ijpf::filter opencv_imgproc opencv_videoio GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_camera_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Scenario files (unit) and a full scenario with its video (label scenario).
add_executable(ijpf_scenario_file_tests scenario/scenario_file_test.cc)
target_compile_definitions(ijpf_scenario_file_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_scenario_file_tests PRIVATE ijpf::scenarios GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_scenario_file_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The experiment loop's stages and recorders against a scripted hand (unit: no Bullet, no rendering).
add_executable(ijpf_scenario_unit_tests scenario/loop_test.cc)
target_link_libraries(ijpf_scenario_unit_tests PRIVATE ijpf::scenarios opencv_imgcodecs GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_scenario_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# openhand_node's servo positions (issue 18; the ROS node itself: ros/, label ros).
add_executable(ijpf_openhand_tests scenario/openhand_test.cc)
target_compile_definitions(ijpf_openhand_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_openhand_tests PRIVATE ijpf::scenarios GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_openhand_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# The backend a scenario makes: the grasp draw (unit) and the twin's trials (sim).
add_executable(ijpf_grasp_draw_tests scenario/grasp_draw_test.cc)
target_compile_definitions(ijpf_grasp_draw_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_grasp_draw_tests PRIVATE ijpf::scenarios GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_grasp_draw_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
add_executable(ijpf_backend_tests scenario/backend_test.cc)
target_compile_definitions(ijpf_backend_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_backend_tests PRIVATE ijpf::scenarios ijpf::sim GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_backend_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Hostile input through the binary: each case fails before anything moves (unit).
add_executable(ijpf_hostile_tests scenario/hostile_test.cc)
target_compile_definitions(ijpf_hostile_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IJPF_BINARY="$<TARGET_FILE:ijpf>")
target_link_libraries(ijpf_hostile_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main ijpf_options)
add_dependencies(ijpf_hostile_tests ijpf)
gtest_discover_tests(ijpf_hostile_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(ijpf_scenario_tests scenario/run_test.cc)
target_compile_definitions(ijpf_scenario_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       IJPF_BINARY="$<TARGET_FILE:ijpf>")
target_link_libraries(ijpf_scenario_tests PRIVATE nlohmann_json::nlohmann_json opencv_videoio GTest::gtest_main ijpf_options)
add_dependencies(ijpf_scenario_tests ijpf)
gtest_discover_tests(ijpf_scenario_tests PROPERTIES LABELS scenario DISCOVERY_TIMEOUT 60)

# Sweeps and reports (issue 17): bad sweep files and what goes to Slurm (a stand-in sbatch), unit;
# local sweeps of short runs on the twin (resume, a failing run, Ctrl-C), sweep; the same
# sweep on a real one-node Slurm cluster against the local one, slurm.
foreach(t IN ITEMS sweep_cli sweep slurm)
  add_executable(ijpf_${t}_tests scenario/${t}_test.cc)
  target_compile_definitions(ijpf_${t}_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IJPF_BINARY="$<TARGET_FILE:ijpf>")
  target_link_libraries(ijpf_${t}_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main ijpf_options)
  add_dependencies(ijpf_${t}_tests ijpf)
endforeach()
gtest_discover_tests(ijpf_sweep_cli_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
gtest_discover_tests(ijpf_sweep_tests PROPERTIES LABELS sweep TIMEOUT 900 DISCOVERY_TIMEOUT 60)
# A one-node Slurm cluster the test starts and stops itself (root, slurm-wlm and munge; skipped
# without them), alone: its daemons and its runs would crowd any test beside it.
gtest_discover_tests(ijpf_slurm_tests PROPERTIES LABELS slurm RUN_SERIAL TRUE TIMEOUT 900 DISCOVERY_TIMEOUT 60)

# Hardware in the loop (label hil): the twin server against the Dynamixel backend in real time,
# in one process, then one whole scenario through both binaries under bus and camera faults: it
# must complete, with the moves and the path error within twice --hal sim's (through the
# backend the path error runs 1.1 to 1.9 times sim's, BENCHMARKS.md, so 30% would fail at random).
# Each alone on the machine (RUN_SERIAL): real time must not wait for another test's core.
add_executable(ijpf_twin_server_tests scenario/twin_server_test.cc)
target_compile_definitions(ijpf_twin_server_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_twin_server_tests PRIVATE ijpf::scenarios ijpf::dynamixel ijpf::hal ijpf::sim GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_twin_server_tests PROPERTIES LABELS hil RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
add_test(NAME hil.heart_small_with_faults
         COMMAND $<TARGET_FILE:ijpf> bench hil heart_small --seeds 1 --bus-fault-rate 0.01 --frame-fault-rate 0.02
                 --tolerance 1 --out ${CMAKE_CURRENT_BINARY_DIR}/hil-ci
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(hil.heart_small_with_faults PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 600)

# The command line.
add_test(NAME cli.bench_filter_json
         COMMAND ${CMAKE_COMMAND} -DIJPF=$<TARGET_FILE:ijpf> -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_filter.cmake)
set_tests_properties(cli.bench_filter_json PROPERTIES LABELS unit)

# The Dynamixel backend: codecs (fast, also unit) and the backend against the emulated bus on a
# pty (label dynamixel).
add_executable(ijpf_dynamixel_unit_tests dynamixel/calibration_test.cc dynamixel/protocol_test.cc)
target_compile_definitions(ijpf_dynamixel_unit_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ijpf_dynamixel_unit_tests PRIVATE ijpf::dynamixel GTest::gtest_main ijpf_options)
gtest_discover_tests(ijpf_dynamixel_unit_tests TEST_LIST ijpf_dynamixel_unit_list PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# Both labels: gtest_discover_tests cannot pass a list as a property value, so a file of our own,
# included by ctest after the discovered list, sets them.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dynamixel_unit_labels.cmake
     "foreach(t IN LISTS ijpf_dynamixel_unit_list)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"unit;dynamixel\")\nendforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/dynamixel_unit_labels.cmake)

add_executable(ijpf_dynamixel_tests dynamixel/hand_test.cc)
target_compile_definitions(ijpf_dynamixel_tests PRIVATE IJPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                        IJPF_BINARY="$<TARGET_FILE:ijpf>")
target_link_libraries(ijpf_dynamixel_tests PRIVATE ijpf::dynamixel ijpf::sim ijpf::scenarios nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio
                                                   GTest::gtest_main ijpf_options)
add_dependencies(ijpf_dynamixel_tests ijpf)
gtest_discover_tests(ijpf_dynamixel_tests PROPERTIES LABELS dynamixel DISCOVERY_TIMEOUT 60)

# The fuzz targets' corpora (seeds and the regressions fuzzing found), replayed through each
# target without libFuzzer (unit): tests/fuzz/replay_main.cc.
foreach(t dynamixel_parser dynamixel_bus scenario hardware prior urdf calibration csv_path)
  add_executable(replay_${t} fuzz/${t}_fuzz.cc fuzz/replay_main.cc)
  target_link_libraries(replay_${t} PRIVATE ijpf::scenarios ijpf_options)
  add_test(NAME fuzz_corpus.${t} COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t})
  set_tests_properties(fuzz_corpus.${t} PROPERTIES LABELS unit)
endforeach()
