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

find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include)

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

# ---------------------------------------------------------------------------------------------------------------
# Benchmarks (bench/bench_*.cpp): Google Benchmark programs that print machine-readable figures; scripts/bench
# runs them. Built with everything else so that they cannot rot.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB _benches CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/bench/bench_*.cpp")
  foreach(_bench_src ${_benches})
    get_filename_component(_bench ${_bench_src} NAME_WE)
    add_executable(${_bench} ${_bench_src})
    target_link_libraries(${_bench} ardrone_nav_core benchmark::benchmark)
  endforeach()
else()
  message(WARNING "Google Benchmark (libbenchmark-dev) not found: benchmarks are not built")
endif()

# ---------------------------------------------------------------------------------------------------------------
# Tests. gtest on the core: test/core/<module>/test_<name>.cpp -> test_<module>_<name>, linked to its module.
if(CATKIN_ENABLE_TESTING)
  file(GLOB _core_tests CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/test/core/*/test_*.cpp")
  foreach(_test_src ${_core_tests})
    get_filename_component(_test_name ${_test_src} NAME_WE)
    get_filename_component(_test_dir ${_test_src} DIRECTORY)
    get_filename_component(_test_module ${_test_dir} NAME)
    string(REGEX REPLACE "^test_" "" _test_name ${_test_name})
    set(_target test_${_test_module}_${_test_name})
    catkin_add_gtest(${_target} ${_test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_link_libraries(${_target} ardrone_nav_${_test_module} opencv_imgcodecs gtest_main)
    target_compile_definitions(${_target} PRIVATE
      ARDRONE_NAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ARDRONE_NAV_TOOLS_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  endforeach()

  # The core includes no header of any catkin package (and none of this package's generated messages).
  add_test(NAME core_ros_free
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_core_ros_free.py --source-dir ${PROJECT_SOURCE_DIR})

  # The command-line tools against real encoded input: exit codes and messages.
  add_test(NAME tools_cli
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/tools/test_tools_cli.py
                   --tools-dir ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
