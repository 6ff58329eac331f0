# The ROS 1 package openhand_node (docs/ros.md): the lab's openhand_node services over ijpf's
# HAL (scenarios/openhand.h holds the logic, with no ROS in it), built with catkin from inside
# this project's build: the generated service types and the node go to build/devel/, as a
# catkin workspace's devel space would hold them. Skipped, with one line, where ROS is absent.
project(openhand_node CXX)       # catkin wants the package's name as the project's
set(BUILD_SHARED_LIBS OFF)        # else catkin's option() would make it ON in the cache, for all of ijpf
set(CATKIN_ENABLE_TESTING OFF)  # the rostests are ctest's (label ros); catkin's gtest copy is not wanted
# Debian's catkin and genmsg modules are the system Python's; a python3 earlier on PATH (pyenv,
# a virtualenv) lacks them.
if(NOT PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3)
endif()
find_package(catkin QUIET COMPONENTS roscpp std_msgs geometry_msgs sensor_msgs message_generation)
if(NOT catkin_FOUND OR NOT roscpp_FOUND OR NOT message_generation_FOUND OR NOT sensor_msgs_FOUND OR NOT geometry_msgs_FOUND)
  message(STATUS "ros/: not built: ROS 1 (catkin, roscpp, message_generation, geometry_msgs, sensor_msgs) is not installed; scripts/setup installs it")
  return()
endif()
message(STATUS "ros/: building the ROS 1 package openhand_node (catkin ${catkin_VERSION}) into ${CATKIN_DEVEL_PREFIX}")

add_service_files(DIRECTORY srv FILES
  MoveServos.srv ReadServos.srv TorqueServos.srv OperatingMode.srv HoldServos.srv
  ReadLoad.srv ReadCurrent.srv ReadTemperature.srv RunExperiment.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
catkin_package(CATKIN_DEPENDS roscpp std_msgs geometry_msgs sensor_msgs message_runtime)

add_executable(openhand_node_ros src/openhand_node.cc)
set_target_properties(openhand_node_ros PROPERTIES OUTPUT_NAME openhand_node
                      RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib/openhand_node)
target_include_directories(openhand_node_ros SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(openhand_node_ros PRIVATE ijpf::scenarios ${catkin_LIBRARIES} ijpf_options)
add_dependencies(openhand_node_ros openhand_node_generate_messages_cpp)

if(IJPF_BUILD_TESTS)
  find_program(IJPF_ROSTEST rostest)
  if(NOT IJPF_ROSTEST)
    message(STATUS "ros/: the rostests need rostest (python3-rostest); not added")
  else()
    # rostest starts its own master (port 22422), so the ros tests take turns.
    set(ros_env ROS_PACKAGE_PATH=${CMAKE_CURRENT_SOURCE_DIR}
                CMAKE_PREFIX_PATH=${CATKIN_DEVEL_PREFIX}
                PYTHONPATH=${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}
                ROS_HOME=${CMAKE_BINARY_DIR}/ros_home ROS_HOSTNAME=127.0.0.1 IJPF_ROOT=${ijpf_SOURCE_DIR})
    foreach(t services experiment hand)
      add_test(NAME ros.${t} COMMAND ${IJPF_ROSTEST} openhand_node ${t}.test
                                     ijpf:=$<TARGET_FILE:ijpf> out:=${CMAKE_BINARY_DIR}/ros_runs)
      # rostest reports SUCCESS with "TESTS: 0" when a test script dies before its first test.
      set_tests_properties(ros.${t} PROPERTIES LABELS ros ENVIRONMENT "${ros_env}" RESOURCE_LOCK ros_master TIMEOUT 600
                                               FAIL_REGULAR_EXPRESSION "\\* TESTS: 0;RESULT: FAIL")
    endforeach()
  endif()
endif()
