# libFuzzer targets for the parsers of untrusted network input (clang only):
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
#   build-fuzz/fuzz_mavlink -max_total_time=30 fuzz/corpus/mavlink
# scripts/fuzz.sh does both for every target. Each target compiles the sources it tests
# directly, with AddressSanitizer and UndefinedBehaviorSanitizer, so that the rest of the
# project need not be built with clang.
cmake_minimum_required(VERSION 3.16)
project(viso_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/: libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(FUZZ_FLAGS -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)

function(viso_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${ROOT}/core/include ${ROOT}/live/include)
  target_compile_options(${name} PRIVATE ${FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${FUZZ_FLAGS})
endfunction()

viso_fuzz_target(fuzz_mavlink fuzz_mavlink.cpp ${ROOT}/live/src/mavlink.cpp ${ROOT}/live/src/mavlink_messages.cpp)
viso_fuzz_target(fuzz_tlog fuzz_tlog.cpp ${ROOT}/live/src/tlog.cpp ${ROOT}/live/src/mavlink.cpp)
# The DVL A50's JSON reports (nlohmann_json's parser as Debian ships it).
find_package(nlohmann_json 3 REQUIRED)
viso_fuzz_target(fuzz_dvl_a50 fuzz_dvl_a50.cpp ${ROOT}/live/src/dvl_a50.cpp ${ROOT}/live/src/clock_offset.cpp
                 ${ROOT}/core/src/timing.cpp)
target_include_directories(fuzz_dvl_a50 PRIVATE /usr/include/eigen3 /usr/include/opencv4)
target_link_libraries(fuzz_dvl_a50 PRIVATE nlohmann_json::nlohmann_json)

# The Range Image Protocol parser (sonar/): its protobuf code generated here with protoc.
find_package(Protobuf REQUIRED)
protobuf_generate_cpp(RIP_SRCS RIP_HDRS ${ROOT}/sonar/proto/range_image_protocol.proto)
viso_fuzz_target(fuzz_rip fuzz_rip.cpp ${ROOT}/sonar/src/sonar_file.cpp ${ROOT}/io/src/csv.cpp ${RIP_SRCS})
target_include_directories(fuzz_rip PRIVATE ${ROOT}/sonar/include ${ROOT}/io/include ${CMAKE_CURRENT_BINARY_DIR}
                           /usr/include/eigen3 /usr/include/opencv4)
target_link_libraries(fuzz_rip PRIVATE protobuf::libprotobuf snappy z)

# The file readers of io/ (a sequence folder's CSV files, PCD scans, sensor.yaml): the whole of
# io/ and core/ compiled here, OpenCV and yaml-cpp linked as they are.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
file(GLOB IO_SRCS ${ROOT}/io/src/*.cpp ${ROOT}/core/src/*.cpp)
foreach(t fuzz_pcd fuzz_csv fuzz_sensor_yaml)
  viso_fuzz_target(${t} ${t}.cpp ${IO_SRCS})
  target_include_directories(${t} PRIVATE ${ROOT}/io/include /usr/include/eigen3 ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(${t} PRIVATE ${OpenCV_LIBS} yaml-cpp)
endforeach()

# One ROS bag message's bytes (tools/src/bag_messages.cpp): the layout check, roscpp's
# deserialisation and the conversions, with Debian's ROS headers and serialisation libraries.
find_path(ROS_SERIALIZATION_INCLUDE ros/serialization.h)
find_path(SENSOR_MSGS_INCLUDE sensor_msgs/Imu.h)
find_library(ROSCPP_SERIALIZATION_LIB roscpp_serialization)
find_library(ROSTIME_LIB rostime)
find_library(CPP_COMMON_LIB cpp_common)
if(ROS_SERIALIZATION_INCLUDE AND SENSOR_MSGS_INCLUDE AND ROSCPP_SERIALIZATION_LIB AND ROSTIME_LIB AND CPP_COMMON_LIB)
  viso_fuzz_target(fuzz_bag_message fuzz_bag_message.cpp ${ROOT}/tools/src/bag_messages.cpp)
  target_compile_definitions(fuzz_bag_message PRIVATE VISO_HAVE_ROSBAG=1)
  target_include_directories(fuzz_bag_message PRIVATE ${ROOT}/tools/include /usr/include/eigen3 ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(fuzz_bag_message PRIVATE ${OpenCV_LIBS} ${ROSCPP_SERIALIZATION_LIB} ${ROSTIME_LIB}
                        ${CPP_COMMON_LIB})
else()
  message(STATUS "fuzz_bag_message: off (install libroscpp-serialization-dev libsensor-msgs-dev)")
endif()
