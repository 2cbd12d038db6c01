cmake_minimum_required(VERSION 3.16)
project(viso_f VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# The estimator's matrix algebra (Eigen) and its pixel loops vectorise with the build machine's
# instruction set (AVX2/FMA where it has them). Eigen's alignment stays at 16 bytes, the one that
# Debian's PCL and OpenCV were built with, so Eigen objects keep one layout across those
# libraries. Binaries then run only on CPUs like the build machine's: -DVISO_NATIVE=OFF for
# portable ones.
option(VISO_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
if(VISO_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native VISO_HAS_MARCH_NATIVE)
  if(VISO_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    # GCC 12.1-12.2 (Debian 12's is 12.2) reports its own AVX-512 intrinsics' deliberately
    # undefined operands (_mm256_undefined_pd in avx512fintrin.h) as uninitialised wherever
    # Eigen's AVX-512 kernels are inlined (GCC bug 105593, fixed in 12.3), and Eigen's 8-wide
    # stores in dead branches for 2x2 blocks as out of bounds: about 1900 false warnings on an
    # AVX-512 build machine, which would bury a real one. Off there only; other CPUs and
    # compilers keep these warnings.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
       AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 12.3)
      include(CheckCXXSourceCompiles)
      set(CMAKE_REQUIRED_FLAGS -march=native)
      check_cxx_source_compiles("#ifndef __AVX512F__\n#error no AVX-512\n#endif\nint main() { return 0; }"
                                VISO_NATIVE_HAS_AVX512)
      unset(CMAKE_REQUIRED_FLAGS)
      if(VISO_NATIVE_HAS_AVX512)
        add_compile_options(-Wno-uninitialized -Wno-maybe-uninitialized -Wno-array-bounds)
      endif()
    endif()
  endif()
endif()
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16)

# A checking build: AddressSanitizer and UndefinedBehaviorSanitizer, any undefined behaviour fatal
# (configure a separate folder with -DVISO_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo; the
# whole ctest suite passes in it at about 7x the Release time).
option(VISO_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(VISO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

option(VISO_BUILD_TESTS "Build the Catch2 tests" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)

set(VISO_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared real test data")

# One library per top-level folder (DESIGN.md); order follows the dependency graph.
add_subdirectory(core)
add_subdirectory(filter)
add_subdirectory(vision)
add_subdirectory(sonar)
add_subdirectory(calib)
add_subdirectory(map)
add_subdirectory(sim)
add_subdirectory(tools)

if(VISO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
