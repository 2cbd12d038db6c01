# viso_tools: the System pipeline, evaluation and the command's subcommands; `viso` is the program.
find_package(CLI11 CONFIG REQUIRED)
file(GLOB VISO_TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(viso_tools STATIC ${VISO_TOOLS_SOURCES})
target_include_directories(viso_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(viso_tools PUBLIC viso_core viso_filter viso_vision viso_sonar viso_calib viso_map viso_sim
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(viso_tools PRIVATE VISO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(viso app/main.cpp)
target_link_libraries(viso PRIVATE viso_tools)
