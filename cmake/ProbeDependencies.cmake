# Every dependency comes from a Debian 12 package (scripts/install-deps.sh installs them all).
# The build finds all of them now, including those that only later parts of the tree use,
# so that a missing package fails at configure time with its name, not halfway through a build.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

find_package(OpenImageIO 2.4 CONFIG REQUIRED)      # OpenImageIO::OpenImageIO
find_package(Imath 3 CONFIG REQUIRED)              # Imath::Imath
find_package(OpenEXR 3 CONFIG REQUIRED)            # OpenEXR::OpenEXR
find_package(PNG 1.6 REQUIRED)                     # PNG::PNG (libpng, for the usual PNGs)
# Debian 12's OpenColorIOConfig.cmake (in /usr/share/cmake) computes its prefix from that
# location and names an include path of "/include" that does not exist, which CMake rejects on
# any target that links it: take OpenColorIO from its pkg-config file instead.
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)  # PkgConfig::OCIO
set(OpenColorIO_VERSION "${OCIO_VERSION}")
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs photo video)
find_package(Ceres 2.1 REQUIRED)                   # Ceres::ceres
find_package(glfw3 3.3 REQUIRED)                   # glfw
find_package(glm REQUIRED)                         # glm::glm
find_package(CLI11 2 REQUIRED)                     # CLI11::CLI11
find_package(nlohmann_json 3 REQUIRED)             # nlohmann_json::nlohmann_json
find_package(assimp 5 REQUIRED)                    # assimp::assimp
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)  # PkgConfig::EPOXY
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)      # PkgConfig::EGL
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # PkgConfig::IMGUI (static, with the GLFW and OpenGL 3 backends)

if(PROBE_BUILD_TESTS)
  find_package(GTest REQUIRED)                     # GTest::gtest, GTest::gtest_main
endif()
if(PROBE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)                 # benchmark::benchmark
endif()

message(STATUS "probe dependencies: OpenImageIO ${OpenImageIO_VERSION}, OpenEXR ${OpenEXR_VERSION}, "
               "OpenColorIO ${OpenColorIO_VERSION}, OpenCV ${OpenCV_VERSION}, Ceres ${Ceres_VERSION}, "
               "GLFW ${glfw3_VERSION}, CLI11 ${CLI11_VERSION}, Assimp ${assimp_VERSION}")
