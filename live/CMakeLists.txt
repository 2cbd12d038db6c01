# viso_live: the onboard runtime's parts: MAVLink framing and messages, telemetry logs, UDP
# sockets, the controller's pose feed (ODOMETRY to ArduSub) and the real-time runtime.
file(GLOB VISO_LIVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
viso_add_library(live ${VISO_LIVE_SOURCES})
target_link_libraries(viso_live PUBLIC viso_core viso_filter viso_estimator viso_io viso_sonar PRIVATE opencv_videoio
  nlohmann_json::nlohmann_json)
