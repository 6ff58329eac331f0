# Every dependency comes from Debian's packages (scripts/setup installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# JSON for prior files and metrics: nlohmann/json, header-only, the de-facto standard.
find_package(nlohmann_json 3.2 REQUIRED)
# Command line of `ijpf`: CLI11, header-only, subcommands and --help for free.
find_package(CLI11 REQUIRED)
# Scenario files: yaml-cpp, Debian's YAML library for C++ (validated key by key in scenarios/).
find_package(yaml-cpp REQUIRED)
# Threads of the particle filter: OpenMP (libgomp ships with GCC).
find_package(OpenMP REQUIRED COMPONENTS CXX)

# The twin (sim/). Bullet must be the float64 build: CMake's own find_package(Bullet) would pick
# the single-precision libraries on Debian.
find_package(PkgConfig REQUIRED)
# IJPF_BULLET_SINGLE builds against the single-precision libraries instead, only to measure what
# float64 costs (BENCHMARKS.md, issue 15); the twin ships on float64.
option(IJPF_BULLET_SINGLE "Build the twin on Bullet's float32 libraries (a comparison only)" OFF)
if(IJPF_BULLET_SINGLE)
  pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet)
  message(WARNING "IJPF_BULLET_SINGLE: the twin is built on Bullet's float32 libraries, not the shipped float64 build")
else()
  pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
  if(NOT "${BULLET64_CFLAGS}" MATCHES "BT_USE_DOUBLE_PRECISION")
    message(FATAL_ERROR "bullet-float64.pc does not define BT_USE_DOUBLE_PRECISION: "
                        "this is not the float64 build of Bullet")
  endif()
endif()
# The hand description: urdfdom (which parses with TinyXML, also used for ijpf's extension).
find_package(urdfdom REQUIRED)
# The POM tracker (hal/): AprilTag 3's CMake config gives apriltag::apriltag; OpenCV for the
# pose (solvePnP's IPPE_SQUARE gives both planar solutions), image handling and video.
find_package(apriltag 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d imgcodecs videoio)
# The renderer (sim/): OSMesa, off-screen, no display.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# The twin server's camera stream (MJPEG over HTTP): cpp-httplib, Debian's HTTP server library,
# rather than a hand-written one (request parsing, keep-alive, a thread per client).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Tracking videos (hal/src/video.cc): FFmpeg's libraries directly, for x264's preset, which
# OpenCV's VideoWriter cannot set (BENCHMARKS.md, issue 15). Debian's libavcodec has libx264.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
