file(GLOB VISO_TEST_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
viso_add_test(test_calib SOURCES ${VISO_TEST_CALIB_SOURCES} LIBS viso_calib yaml-cpp opencv_imgcodecs)
