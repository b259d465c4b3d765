cmake_minimum_required(VERSION 3.16)
project(ardrone_nav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  # Benchmarks and the simulator need optimised code; keep symbols for profiling and backtraces.
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra)
option(ARDRONE_NAV_WERROR "Treat compiler warnings as errors" OFF)
if(ARDRONE_NAV_WERROR)
  add_compile_options(-Werror)
endif()
# Sanitizers for the whole build (scripts/test --sanitize address,undefined builds the core tests with them in a
# workspace of their own): every target of this package, not the libraries it links (ViSP, OpenCV).
set(ARDRONE_NAV_SANITIZE "" CACHE STRING "-fsanitize= list for every target, e.g. address,undefined (empty: none)")
if(ARDRONE_NAV_SANITIZE)
  add_compile_options(-fsanitize=${ARDRONE_NAV_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ARDRONE_NAV_SANITIZE})
endif()

# ROS layer: everything below the core. The core itself (cmake/ardrone_nav_core.cmake) never sees these.
set(ARDRONE_NAV_CATKIN_COMPONENTS
  roscpp nodelet pluginlib std_msgs std_srvs geometry_msgs sensor_msgs nav_msgs rosgraph_msgs
  visualization_msgs diagnostic_msgs tf2 tf2_ros tf2_geometry_msgs image_transport camera_info_manager cv_bridge
  diagnostic_updater dynamic_reconfigure message_generation rosbag)
find_package(catkin REQUIRED COMPONENTS ${ARDRONE_NAV_CATKIN_COMPONENTS})

# Messages, services and dynamic_reconfigure configs: every file in msg/, srv/, cfg/.
file(GLOB _msg_files RELATIVE "${PROJECT_SOURCE_DIR}/msg" CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/msg/*.msg")
file(GLOB _srv_files RELATIVE "${PROJECT_SOURCE_DIR}/srv" CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/srv/*.srv")
file(GLOB _cfg_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/cfg/*.cfg")
if(_msg_files)
  add_message_files(FILES ${_msg_files})
endif()
if(_srv_files)
  add_service_files(FILES ${_srv_files})
endif()
if(_msg_files OR _srv_files)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs nav_msgs)
endif()
if(_cfg_files)
  generate_dynamic_reconfigure_options(${_cfg_files})
endif()

# devel/setup.bash exports ARDRONE_NAV_TEXTURES, so that ardrone_sim finds the default world's textures.
catkin_add_env_hooks(50.ardrone_nav_textures SHELLS sh DIRECTORY ${PROJECT_SOURCE_DIR}/env-hooks)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS message_runtime roscpp nodelet std_msgs std_srvs geometry_msgs sensor_msgs nav_msgs
                 visualization_msgs tf2_ros image_transport camera_info_manager dynamic_reconfigure)

# ---------------------------------------------------------------------------------------------------------------
# The ROS-free core (see cmake/ardrone_nav_core.cmake), then the proof that it stays ROS-free at link level.
include(cmake/ardrone_nav_core.cmake)
get_property(_core_modules GLOBAL PROPERTY ARDRONE_NAV_CORE_MODULES)
foreach(_module ${_core_modules})
  get_target_property(_links ${_module} LINK_LIBRARIES)
  get_target_property(_interface_links ${_module} INTERFACE_LINK_LIBRARIES)
  foreach(_lib ${_links} ${_interface_links})
    if(_lib AND catkin_LIBRARIES AND "${_lib}" IN_LIST catkin_LIBRARIES)
      message(FATAL_ERROR "core module ${_module} links the catkin library ${_lib}: the core must stay ROS-free")
    endif()
  endforeach()
endforeach()

# ---------------------------------------------------------------------------------------------------------------
# The ROS layer. src/ros/*.cpp: glue shared by the nodelets and nodes (conversions, parameters) -> ardrone_nav_ros.
# src/nodelets/*.cpp: the nodelets (wiring only), one plugin library registered in nodelet_plugins.xml.
# src/sim/ardrone_sim_node.cpp: the simulator process.
set(_ros_generated_targets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
file(GLOB _ros_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/ros/*.cpp")
if(_ros_sources)
  add_library(ardrone_nav_ros ${_ros_sources})
  target_include_directories(ardrone_nav_ros PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(ardrone_nav_ros PUBLIC ardrone_nav_core ${catkin_LIBRARIES})
  foreach(_gen ${_ros_generated_targets})
    if(TARGET ${_gen})
      add_dependencies(ardrone_nav_ros ${_gen})
    endif()
  endforeach()
  set(_ros_glue ardrone_nav_ros)
endif()
file(GLOB _nodelet_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/nodelets/*.cpp")
if(_nodelet_sources)
  add_library(ardrone_nav_nodelets ${_nodelet_sources})
  target_include_directories(ardrone_nav_nodelets PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(ardrone_nav_nodelets ${_ros_glue} ardrone_nav_core ${catkin_LIBRARIES})
  foreach(_gen ${_ros_generated_targets})
    if(TARGET ${_gen})
      add_dependencies(ardrone_nav_nodelets ${_gen})
    endif()
  endforeach()
  install(TARGETS ardrone_nav_nodelets LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()
if(EXISTS "${PROJECT_SOURCE_DIR}/src/sim/ardrone_sim_node.cpp")
  add_executable(ardrone_sim src/sim/ardrone_sim_node.cpp)
  target_include_directories(ardrone_sim PRIVATE include ${catkin_INCLUDE_DIRS})
  target_link_libraries(ardrone_sim ${_ros_glue} ardrone_nav_core ${catkin_LIBRARIES})
  foreach(_gen ${_ros_generated_targets})
    if(TARGET ${_gen})
      add_dependencies(ardrone_sim ${_gen})
    endif()
  endforeach()
  install(TARGETS ardrone_sim RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
# src/tools_ros/<name>.cpp -> <name>: command-line tools that read bags (calibrate_model), linked to the ROS glue.
file(GLOB _ros_tool_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/tools_ros/*.cpp")
foreach(_tool_src ${_ros_tool_sources})
  get_filename_component(_tool ${_tool_src} NAME_WE)
  add_executable(${_tool} ${_tool_src})
  target_include_directories(${_tool} PRIVATE include ${catkin_INCLUDE_DIRS})
  target_link_libraries(${_tool} ${_ros_glue} ardrone_nav_core ${catkin_LIBRARIES})
  foreach(_gen ${_ros_generated_targets})
    if(TARGET ${_gen})
      add_dependencies(${_tool} ${_gen})
    endif()
  endforeach()
  install(TARGETS ${_tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# ---------------------------------------------------------------------------------------------------------------
# Command-line tools (src/tools/<name>.cpp -> <name>), installed next to the nodes.
file(GLOB _tool_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/tools/*.cpp")
set(ARDRONE_NAV_TOOLS "")
foreach(_tool_src ${_tool_sources})
  get_filename_component(_tool ${_tool_src} NAME_WE)
  add_executable(${_tool} ${_tool_src})
  target_link_libraries(${_tool} ardrone_nav_core opencv_imgcodecs)
  list(APPEND ARDRONE_NAV_TOOLS ${_tool})
endforeach()
if(ARDRONE_NAV_TOOLS)
  install(TARGETS ${ARDRONE_NAV_TOOLS} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# Data the nodes and users read at run time, and the Python tools.
install(DIRECTORY launch config worlds flightplans rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS scripts/convert_ardrone_autonomy_bag scripts/extract_textures.py scripts/mission_runner
                 scripts/make_trajectory.py scripts/castle_to_tum.py
        DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---------------------------------------------------------------------------------------------------------------
# Benchmarks (bench/bench_*.cpp): Google Benchmark programs that print machine-readable figures; scripts/bench
# runs them. Built with everything else so that they cannot rot.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB _benches CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/bench/bench_*.cpp")
  foreach(_bench_src ${_benches})
    get_filename_component(_bench ${_bench_src} NAME_WE)
    add_executable(${_bench} ${_bench_src})
    target_link_libraries(${_bench} ardrone_nav_core opencv_imgcodecs benchmark::benchmark)
    target_compile_definitions(${_bench} PRIVATE ARDRONE_NAV_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
  # The driver's figures run up to the ROS messages it publishes (navdata -> ardrone_nav/Navdata, frames ->
  # sensor_msgs/Image), so that benchmark links the ROS glue too.
  if(TARGET bench_driver AND TARGET ardrone_nav_ros)
    target_link_libraries(bench_driver ardrone_nav_ros)
  endif()
else()
  message(WARNING "Google Benchmark (libbenchmark-dev) not found: benchmarks are not built")
endif()

# ---------------------------------------------------------------------------------------------------------------
# Tests. gtest on the core: test/core/<module>/test_<name>.cpp -> test_<module>_<name>, linked to its module.
if(CATKIN_ENABLE_TESTING)
  file(GLOB _core_tests CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/test/core/*/test_*.cpp")
  add_custom_target(core_tests)  # every gtest of the core and what it needs (scripts/test --sanitize builds this)
  foreach(_test_src ${_core_tests})
    get_filename_component(_test_name ${_test_src} NAME_WE)
    get_filename_component(_test_dir ${_test_src} DIRECTORY)
    get_filename_component(_test_module ${_test_dir} NAME)
    string(REGEX REPLACE "^test_" "" _test_name ${_test_name})
    set(_target test_${_test_module}_${_test_name})
    catkin_add_gtest(${_target} ${_test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    add_dependencies(core_tests ${_target})
    target_link_libraries(${_target} ardrone_nav_${_test_module} opencv_imgcodecs opencv_calib3d gtest_main)
    target_compile_definitions(${_target} PRIVATE
      ARDRONE_NAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ARDRONE_NAV_TOOLS_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  endforeach()
  # Estimator tests that fly the simulated drone's core classes (scale and model calibration on the simulator's
  # motion), and tracker tests on images the simulator renders, also link the simulator: test code only, the
  # estimation and tracking modules themselves do not depend on it.
  foreach(_sim_test test_estimation_scale_sim test_estimation_model_calibration test_tracking_initializer)
    if(TARGET ${_sim_test})
      target_link_libraries(${_sim_test} ardrone_nav_sim)
    endif()
  endforeach()
  # The tracker's flight inputs are checked against the estimator's own SLAM geometry (test code only).
  if(TARGET test_tracking_flight_inputs)
    target_link_libraries(test_tracking_flight_inputs ardrone_nav_estimation)
  endif()

  # The core includes no header of any catkin package (and none of this package's generated messages).
  add_test(NAME core_ros_free
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_core_ros_free.py --source-dir ${PROJECT_SOURCE_DIR})

  # No tracked file sends its reader outside the repository (shared notes, a machine's own paths, missing pages).
  add_test(NAME doc_references
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_doc_references.py --source-dir ${PROJECT_SOURCE_DIR})

  # The tracker's threads under ThreadSanitizer (test/tsan): the tracking module compiled a second time,
  # instrumented, for that one test; the other modules and the libraries it uses are not instrumented.
  get_target_property(_tracking_sources ardrone_nav_tracking SOURCES)
  get_target_property(_tracking_links ardrone_nav_tracking LINK_LIBRARIES)
  add_library(ardrone_nav_tracking_tsan STATIC EXCLUDE_FROM_ALL ${_tracking_sources})
  target_include_directories(ardrone_nav_tracking_tsan PUBLIC include)
  target_include_directories(ardrone_nav_tracking_tsan SYSTEM PUBLIC ${VISP_INCLUDE_DIRS})
  target_link_libraries(ardrone_nav_tracking_tsan PUBLIC ${_tracking_links})
  target_compile_options(ardrone_nav_tracking_tsan PRIVATE -fsanitize=thread -O1 -g)
  set_target_properties(ardrone_nav_tracking_tsan PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_executable(test_tracker_tsan EXCLUDE_FROM_ALL test/tsan/test_tracker_tsan.cpp)
  target_compile_options(test_tracker_tsan PRIVATE -fsanitize=thread -O1 -g)
  target_link_options(test_tracker_tsan PRIVATE -fsanitize=thread)
  target_link_libraries(test_tracker_tsan ardrone_nav_tracking_tsan ardrone_nav_evaluation ardrone_nav_sim gtest_main gtest)
  target_compile_definitions(test_tracker_tsan PRIVATE ARDRONE_NAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(tests test_tracker_tsan)
  add_test(NAME tracker_tsan
           COMMAND env "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/test/tsan/tsan.supp halt_on_error=1 exitcode=66"
                   OMP_NUM_THREADS=1 $<TARGET_FILE:test_tracker_tsan>)

  # rostest: test/ros/*.test, with their C++ test nodes test/ros/<name>.cpp (gtest, linked to the ROS layer).
  find_package(rostest REQUIRED)
  file(GLOB _rostest_nodes CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/test/ros/*.cpp")
  foreach(_node_src ${_rostest_nodes})
    get_filename_component(_node ${_node_src} NAME_WE)
    add_executable(${_node} EXCLUDE_FROM_ALL ${_node_src})
    target_include_directories(${_node} PRIVATE include ${catkin_INCLUDE_DIRS} ${GTEST_INCLUDE_DIRS})
    target_link_libraries(${_node} ${_ros_glue} ardrone_nav_core ${catkin_LIBRARIES} gtest)
    foreach(_gen ${_ros_generated_targets})
      if(TARGET ${_gen})
        add_dependencies(${_node} ${_gen})
      endif()
    endforeach()
    add_dependencies(tests ${_node})
  endforeach()
  file(GLOB _rostests CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/test/ros/*.test")
  foreach(_rostest ${_rostests})
    add_rostest(${_rostest})
  endforeach()

  # The command-line tools against real encoded input: exit codes and messages.
  add_test(NAME tools_cli
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_tools_cli.py
                   --tools-dir ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})

  # The visual tracker's evaluation tools: render_sequence's folders, castle_to_tum.py, test/data/trajectories/.
  add_test(NAME evaluation_tools
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_evaluation_tools.py
                   --tools-dir ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION} --source-dir ${PROJECT_SOURCE_DIR})

  # The launch files as roslaunch reads them: roslaunch-check, the nodes and parameters of sim.launch and
  # ardrone.launch with their arguments, the rviz config, the install rules (in the devel space's environment).
  add_test(NAME launch_files
           COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_launch_files.py
                   --source-dir ${PROJECT_SOURCE_DIR})

  # rviz with the shipped config under Xvfb while the simulator flies on vision: the screenshot holds the map and
  # the three paths (and is kept as test_results/rviz_screenshot.png).
  add_test(NAME rviz_screenshot
           COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_rviz_screenshot.py
                   --out ${CMAKE_BINARY_DIR}/test_results/rviz_screenshot.png)

  # scripts/experiments --quick --check: two simulated flights (scale, hold, figure and landing; a hold at 500 ms
  # of round trip) must meet the seed paper's own numbers (docs/experiments.md); the report is kept in
  # test_results/experiments/.
  add_test(NAME experiments_figures
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_experiments.py
                   --source-dir ${PROJECT_SOURCE_DIR})
  add_test(NAME experiments_quick
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/experiments --quick --check --no-build
                   --out ${CMAKE_BINARY_DIR}/test_results/experiments)

  # flightplan_check on every plan in flightplans/ (all valid) and on broken plans (every error, exit status 1).
  add_test(NAME flightplan_check
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_flightplan_check.py
                   --tool ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/flightplan_check
                   --plans ${PROJECT_SOURCE_DIR}/flightplans)
endif()
