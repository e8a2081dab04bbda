# core/predict: per-marker UKF with the variable-turn model (DESIGN section 3.1).
# Included from core/CMakeLists.txt after skel_core is defined.
target_sources(skel_core PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/marker_filter.cc
  ${CMAKE_CURRENT_LIST_DIR}/internal/chi_square.cc
  ${CMAKE_CURRENT_LIST_DIR}/internal/stacked_measurement.cc
)
