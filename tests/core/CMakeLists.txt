viso_add_test(test_core SOURCES test_geometry.cpp test_dataset.cpp test_config.cpp LIBS viso_core)
