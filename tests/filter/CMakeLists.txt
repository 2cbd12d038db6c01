# test_filter: filter core and the MSCKF visual updater (the feature-level synthetic world of
# viso_sim, feature_world.h). Its Monte-Carlo benchmark is `viso bench filter-nees`.
viso_add_test(test_filter
  SOURCES test_state.cpp test_propagation.cpp test_static_init.cpp test_msckf_jacobians.cpp
          test_vio_sim.cpp test_preintegration.cpp test_dynamic_init.cpp test_depth.cpp test_dvl.cpp
  LIBS viso_filter viso_vision viso_io viso_sim)
