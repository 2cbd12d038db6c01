add_library(viso_core STATIC
  src/geometry.cpp
  src/calibration.cpp
  src/csv.cpp
  src/sensor_yaml.cpp
  src/pcd.cpp
  src/dataset.cpp
)
target_include_directories(viso_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(viso_core PUBLIC Eigen3::Eigen yaml-cpp opencv_core opencv_imgcodecs)
