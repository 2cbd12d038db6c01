# viso_core: time, geometry, messages, calibration, config, dataset and trajectory I/O.
file(GLOB VISO_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(viso_core STATIC ${VISO_CORE_SOURCES})
target_include_directories(viso_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(viso_core PUBLIC Eigen3::Eigen yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads)
