# The ROS-free core of ardrone_nav: one static library per module under src/core/<module>/.
#
# This file is included by the catkin CMakeLists.txt and, on its own, by the clang fuzzing tree (fuzz/), so it
# must not use catkin: no catkin_* variables, no catkin macros. The top-level CMakeLists checks after including
# it that no core target links a catkin library, and test/check_core_ros_free.py checks the includes.
#
# Modules (dependencies point down):
#   driver    the AR.Drone 2.0 driver: Link (live/replay/memory), commands, CONFIG handshake, clock mapping,
#             supervision, dead reckoning                              -> protocol, video, net
#   estimation  the state estimator: the 10-state EKF with delay compensation, metric scale, model calibration
#             (uses the driver's dead reckoning for its odometry-only path)  -> driver, Eigen
#   tracking  the visual tracker: PTAM-style keyframe SLAM (frames, initialisation, patch search, robust pose,
#             the mapping thread with Ceres bundle adjustment, relocalisation, map files)  -> util, ViSP, Ceres, OpenCV
#   plan      the flight language (parser, executor) and the autopilot that runs it  -> control
#   control   position PIDs in the body frame, the autopilot's safety state machine -> util
#   sim       the simulated AR.Drone 2.0: physics, sensors, firmware, world, renderer, link  -> protocol, video, net
#   evaluation  the tracker's measuring tools: TUM trajectories and image folders, camera calibration YAML,
#             association, Umeyama alignment, absolute trajectory error  -> util, Eigen, yaml-cpp, OpenCV core
#   sequences the front camera rendered along a trajectory in memory, the tracker run over a sequence (the
#             tracker's tools, tests and benchmark)  -> evaluation, tracking, sim, video
#   net       sockets, pcap captures with IPv4/TCP reassembly          -> util, libpcap
#   video     PaVE framing, H.264 decoder/encoder on libavcodec         -> util, libav*, OpenCV
#   protocol  AT commands, navdata                                      -> util
#   util      results, byte I/O, JSON writing, timing                   -> (nothing)

set(ARDRONE_NAV_CORE_DIR "${CMAKE_CURRENT_LIST_DIR}/..")

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video)
find_package(VISP REQUIRED COMPONENTS visp_core visp_vision visp_klt)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavutil libswscale)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)

# ardrone_nav_core_module(<name> [DEPENDS <targets>...]): a static library from src/core/<name>/*.cpp.
function(ardrone_nav_core_module name)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${ARDRONE_NAV_CORE_DIR}/src/core/${name}/*.cpp")
  if(sources)
    add_library(ardrone_nav_${name} STATIC ${sources})
    set_target_properties(ardrone_nav_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    set(scope PUBLIC)
  else()
    add_library(ardrone_nav_${name} INTERFACE)  # a header-only module
    set(scope INTERFACE)
  endif()
  target_include_directories(ardrone_nav_${name} ${scope} "${ARDRONE_NAV_CORE_DIR}/include")
  target_compile_features(ardrone_nav_${name} ${scope} cxx_std_17)
  target_link_libraries(ardrone_nav_${name} ${scope} ${ARG_DEPENDS})
  set_property(GLOBAL APPEND PROPERTY ARDRONE_NAV_CORE_MODULES ardrone_nav_${name})
endfunction()

ardrone_nav_core_module(util)
ardrone_nav_core_module(protocol DEPENDS ardrone_nav_util)
ardrone_nav_core_module(video DEPENDS ardrone_nav_util PkgConfig::LIBAV opencv_core opencv_imgproc)
ardrone_nav_core_module(net DEPENDS ardrone_nav_util PkgConfig::PCAP)
ardrone_nav_core_module(sim DEPENDS ardrone_nav_protocol ardrone_nav_video ardrone_nav_net Eigen3::Eigen yaml-cpp
                        opencv_core opencv_imgproc opencv_imgcodecs)

ardrone_nav_core_module(driver DEPENDS ardrone_nav_protocol ardrone_nav_video ardrone_nav_net)
ardrone_nav_core_module(estimation DEPENDS ardrone_nav_util ardrone_nav_driver Eigen3::Eigen)
ardrone_nav_core_module(control DEPENDS ardrone_nav_util Eigen3::Eigen)
ardrone_nav_core_module(tracking DEPENDS ardrone_nav_util Eigen3::Eigen visp_core visp_vision visp_klt Ceres::ceres
                        opencv_core opencv_imgproc opencv_features2d opencv_calib3d opencv_video)
target_include_directories(ardrone_nav_tracking SYSTEM PUBLIC ${VISP_INCLUDE_DIRS})
ardrone_nav_core_module(evaluation DEPENDS ardrone_nav_util Eigen3::Eigen yaml-cpp opencv_core)
ardrone_nav_core_module(sequences DEPENDS ardrone_nav_evaluation ardrone_nav_tracking ardrone_nav_sim ardrone_nav_video)
ardrone_nav_core_module(plan DEPENDS ardrone_nav_control ardrone_nav_util)

# The whole core, for tools and benchmarks.
add_library(ardrone_nav_core INTERFACE)
get_property(_core_modules GLOBAL PROPERTY ARDRONE_NAV_CORE_MODULES)
target_link_libraries(ardrone_nav_core INTERFACE ${_core_modules})
