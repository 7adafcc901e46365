cmake_minimum_required(VERSION 3.16)
project(trinocular_nbv)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra)
option(TRINOCULAR_WERROR "Treat warnings as errors" OFF)
if(TRINOCULAR_WERROR)
  add_compile_options(-Werror)
endif()
# scripts/sanitize: everything built with AddressSanitizer and UndefinedBehaviorSanitizer, any report fatal.
option(TRINOCULAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(TRINOCULAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# scripts/sanitize also fuzzes: the libFuzzer harnesses of test/fuzz, and coverage instrumentation of the code
# they reach (clang).
option(TRINOCULAR_FUZZ "Build the libFuzzer harnesses (needs clang and TRINOCULAR_SANITIZE)" OFF)
if(TRINOCULAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT TRINOCULAR_SANITIZE)
    message(FATAL_ERROR "TRINOCULAR_FUZZ needs clang (CXX=clang++) and TRINOCULAR_SANITIZE=ON")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# One list for find_package and catkin_package.
set(CATKIN_DEPS
  roscpp nodelet pluginlib std_msgs sensor_msgs geometry_msgs rosgraph_msgs
  message_filters tf2 tf2_ros tf2_eigen tf2_geometry_msgs diagnostic_updater urdf nav_msgs map_msgs visualization_msgs
  actionlib actionlib_msgs std_srvs dynamic_reconfigure move_base_msgs)

find_package(catkin REQUIRED COMPONENTS ${CATKIN_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(PCL REQUIRED COMPONENTS common filters)
find_package(yaml-cpp REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-slam REQUIRED)
find_package(octomap REQUIRED)

add_message_files(FILES ProjectorInfo.msg LocalMap.msg RegistrationReport.msg ViewCandidate.msg
  ViewCandidateArray.msg)
add_service_files(FILES SaveMap.srv PlanView.srv)
add_action_files(FILES AcquireView.action Explore.action)
generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs actionlib_msgs move_base_msgs)
generate_dynamic_reconfigure_options(cfg/Planner.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES trinocular_nbv_core trinocular_nbv_ros
  CATKIN_DEPENDS ${CATKIN_DEPS} message_runtime
  DEPENDS EIGEN3 OpenCV PCL)

include_directories(include ${catkin_INCLUDE_DIRS})
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

# Core: the algorithms, no ROS.
add_library(trinocular_nbv_core
  src/core/sensor_model.cpp
  src/core/world.cpp
  src/core/world_raycaster.cpp
  src/core/pan_tilt_head.cpp
  src/core/trinocular_simulator.cpp
  src/core/stripe_detector.cpp
  src/core/stripe_triangulator.cpp
  src/core/cloud_filter.cpp
  src/core/map_files.cpp
  src/core/local_map.cpp
  src/core/occupancy_mapper.cpp
  src/core/local_map_registration.cpp
  src/core/localizer.cpp
  src/core/voxel_mapper.cpp
  src/core/diff_drive_base.cpp
  src/core/view_sweep.cpp
  src/core/view_decision.cpp
  src/core/grid_navigation.cpp
  src/core/candidate_generator.cpp
  src/core/view_predictor.cpp
  src/core/next_view_planner.cpp
  src/core/exploration_progress.cpp
  src/core/path_follower.cpp)
target_link_libraries(trinocular_nbv_core ${OpenCV_LIBS} ${PCL_LIBRARIES} yaml-cpp mrpt::maps mrpt::slam
  ${OCTOMAP_LIBRARIES})

# ROS adapters: message conversions and parameter loaders.
add_library(trinocular_nbv_ros
  src/ros/conversions.cpp
  src/ros/config_loaders.cpp
  src/ros/map_conversions.cpp
  src/ros/planner_conversions.cpp
  src/ros/input_health.cpp
  src/ros/callback_guard.cpp)
target_link_libraries(trinocular_nbv_ros trinocular_nbv_core ${catkin_LIBRARIES})
add_dependencies(trinocular_nbv_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg
  ${catkin_EXPORTED_TARGETS})

# Nodelet plugins, one library per part of the pipeline (each named in nodelet_plugins.xml).
add_library(trinocular_nbv_nodelets
  src/nodelets/simulator_nodelet.cpp
  src/nodelets/stripe_triangulation_nodelet.cpp
  src/nodelets/cloud_filter_nodelet.cpp)
target_link_libraries(trinocular_nbv_nodelets trinocular_nbv_ros ${catkin_LIBRARIES})
set(NODELET_LIBRARIES trinocular_nbv_nodelets)
foreach(part view_acquisition localization mapping planner navigation exploration)
  add_library(trinocular_nbv_${part} src/nodelets/${part}_nodelet.cpp)
  target_link_libraries(trinocular_nbv_${part} trinocular_nbv_ros ${catkin_LIBRARIES})
  list(APPEND NODELET_LIBRARIES trinocular_nbv_${part})
endforeach()

install(TARGETS trinocular_nbv_core trinocular_nbv_ros ${NODELET_LIBRARIES}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config rviz urdf worlds DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS scripts/sensing_demo.py scripts/explore_mission.py scripts/tf_remove_frames.py
        DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES scripts/world_util.py scripts/explore_runner.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# Benchmarks: built by default, run by hand (bench/README in the top README).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(sensing_bench bench/sensing_bench.cpp)
  target_link_libraries(sensing_bench trinocular_nbv_core benchmark::benchmark)
  add_executable(mapping_bench bench/mapping_bench.cpp)
  target_link_libraries(mapping_bench trinocular_nbv_core benchmark::benchmark)
  add_executable(planning_bench bench/planning_bench.cpp)
  target_link_libraries(planning_bench trinocular_nbv_core benchmark::benchmark)
endif()

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)
  # Every launch file parses; the per-nodelet files need the manager they load into.
  roslaunch_add_file_check(launch manager:=trinocular_manager)
  roslaunch_add_file_check(test/ros USE_TEST_DEPENDENCIES)

  foreach(name world world_raycaster pan_tilt_head trinocular_simulator stripe_detector
               stripe_triangulator cloud_filter occupancy_mapper local_map_registration voxel_mapper diff_drive_base
               local_map view_sweep localizer view_decision grid_navigation candidate_generator view_predictor
               next_view_planner path_follower exploration_progress)
    catkin_add_gtest(test_${name} test/core/test_${name}.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_link_libraries(test_${name} trinocular_nbv_core GTest::gtest_main)
  endforeach()
  catkin_add_gtest(test_conversions test/ros/test_conversions.cpp)
  target_link_libraries(test_conversions trinocular_nbv_ros GTest::gtest_main)
  catkin_add_gtest(test_map_conversions test/ros/test_map_conversions.cpp)
  target_link_libraries(test_map_conversions trinocular_nbv_ros GTest::gtest_main)
  catkin_add_gtest(test_callback_guard test/ros/test_callback_guard.cpp)
  target_link_libraries(test_callback_guard trinocular_nbv_ros GTest::gtest_main)
  catkin_add_gtest(test_latest_only_worker test/ros/test_latest_only_worker.cpp)
  target_link_libraries(test_latest_only_worker GTest::gtest_main)

  # The fuzz harnesses of test/fuzz, replayed over their seed inputs and past crashes (scripts/sanitize fuzzes them).
  set(FUZZ_HARNESSES world stripe_detector validators planner_config)
  foreach(h ${FUZZ_HARNESSES})
    catkin_add_gtest(test_fuzz_${h} test/fuzz/fuzz_${h}.cpp test/fuzz/fuzz_replay_test.cpp)
    target_compile_definitions(test_fuzz_${h} PRIVATE FUZZ_HARNESS="${h}"
                               FUZZ_INPUT_DIR="${PROJECT_SOURCE_DIR}/test/fuzz")
    target_link_libraries(test_fuzz_${h} trinocular_nbv_ros GTest::gtest_main)
    add_dependencies(test_fuzz_${h} ${PROJECT_NAME}_generate_messages_cpp)
    if(TRINOCULAR_FUZZ)
      add_executable(fuzz_${h} test/fuzz/fuzz_${h}.cpp)
      target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
      target_link_libraries(fuzz_${h} trinocular_nbv_ros)
      add_dependencies(fuzz_${h} ${PROJECT_NAME}_generate_messages_cpp)
    endif()
  endforeach()

  # Test-only nodelets: one reports the address of every message it receives (zero-copy check), one throws from
  # its callback (exception boundary), two make load (a fast image source and a slow cloud consumer).
  add_library(trinocular_nbv_test_nodelets test/ros/zero_copy_probe.cpp test/ros/throwing_probe.cpp
    test/ros/load_probes.cpp)
  target_link_libraries(trinocular_nbv_test_nodelets trinocular_nbv_ros ${catkin_LIBRARIES})
  add_dependencies(trinocular_nbv_test_nodelets ${catkin_EXPORTED_TARGETS})

  foreach(t plugins accuracy accuracy_distorted zero_copy bad_input_triangulation bad_input_filter sensor_sim_hz
          view_acquisition bad_input_acquisition mapping bad_input_mapping sim_base localization
          bad_input_localization rejection_kidnap rejection_featureless planner navigation exploration
          exploration_faults exploration_unreachable_target replay rviz_screenshot driven_route exception_boundary
          load clock_loop kidnap_lost navigation_restart sim_time_no_clock exploration_simple_room_full
          exploration_simple_room_target)
    add_rostest(test/ros/${t}.test)
  endforeach()
endif()
