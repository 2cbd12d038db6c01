# viso_sonar: sonar front-end (reader, preprocessing, surface features, keyframes, association,
# RANSAC, residual), standalone sonar odometry and the sonar updater. See DESIGN.md.
find_package(Protobuf REQUIRED)
find_package(Snappy CONFIG QUIET)
find_package(ZLIB REQUIRED)

# Range Image Protocol messages (sonar/proto), generated into the build tree.
protobuf_generate_cpp(VISO_SONAR_PROTO_SRCS VISO_SONAR_PROTO_HDRS
                      ${CMAKE_CURRENT_SOURCE_DIR}/proto/range_image_protocol.proto)
add_library(viso_sonar_proto STATIC ${VISO_SONAR_PROTO_SRCS})
target_include_directories(viso_sonar_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(viso_sonar_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(viso_sonar_proto PRIVATE -w)

file(GLOB VISO_SONAR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(viso_sonar STATIC ${VISO_SONAR_SOURCES})
target_include_directories(viso_sonar PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(viso_sonar PUBLIC viso_core viso_filter PRIVATE viso_sonar_proto ZLIB::ZLIB)
if(TARGET Snappy::snappy)
  target_link_libraries(viso_sonar PRIVATE Snappy::snappy)
else()
  target_link_libraries(viso_sonar PRIVATE snappy)
endif()
