# libFuzzer targets for the decoders and parsers that read untrusted bytes. GCC has no libFuzzer, so this is a
# separate clang build tree of the ROS-free core with ASan and UBSan; scripts/fuzz configures, builds and runs it.
cmake_minimum_required(VERSION 3.16)
project(ardrone_nav_fuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Instrument the core for coverage and both sanitizers; only the fuzz targets link libFuzzer's main.
set(_sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
add_compile_options(${_sanitize} -fsanitize=fuzzer-no-link)
add_link_options(-fsanitize=address,undefined)

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/ardrone_nav_core.cmake)
# ViSP's package config appends -fopenmp to CMAKE_CXX_FLAGS; clang would then need libomp's omp.h (through
# Eigen), and no fuzzed code runs in parallel. The ViSP libraries themselves keep their own OpenMP runtime.
string(REPLACE "-fopenmp" "" CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS}")

# fuzz/fuzz_<name>.cpp -> fuzz_<name>, linked to the one core module it exercises (so that only those build).
set(_fuzz_module_at protocol)
set(_fuzz_module_navdata protocol)
set(_fuzz_module_pave video)
set(_fuzz_module_pcap net)
set(_fuzz_module_net_frames net)
set(_fuzz_module_evaluation_text evaluation)
set(_fuzz_module_map_file tracking)
file(GLOB _fuzzers CONFIGURE_DEPENDS "${CMAKE_CURRENT_LIST_DIR}/fuzz_*.cpp")
set(ARDRONE_NAV_FUZZERS "")
foreach(_src ${_fuzzers})
  get_filename_component(_name ${_src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" _short ${_name})
  if(NOT DEFINED _fuzz_module_${_short})
    message(FATAL_ERROR "fuzz/CMakeLists.txt: say which core module ${_name} exercises (_fuzz_module_${_short})")
  endif()
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} ardrone_nav_${_fuzz_module_${_short}})
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  list(APPEND ARDRONE_NAV_FUZZERS ${_name})
endforeach()

# Seeds: valid inputs written by the core's own encoders (no binary files in the repo).
add_executable(make_fuzz_seeds ${CMAKE_CURRENT_LIST_DIR}/make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds ardrone_nav_protocol ardrone_nav_video ardrone_nav_net ardrone_nav_evaluation
                      ardrone_nav_tracking)
add_custom_target(fuzzers DEPENDS ${ARDRONE_NAV_FUZZERS} make_fuzz_seeds)
