# core/eval: building blocks of the occlusion evaluator `skel eval` (gap injection, offline
# reference fills, error statistics). Included from core/CMakeLists.txt after skel_core is defined.
target_sources(skel_core PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/gap_injection.cc
  ${CMAKE_CURRENT_LIST_DIR}/offline_fill.cc
  ${CMAKE_CURRENT_LIST_DIR}/error_stats.cc
  ${CMAKE_CURRENT_LIST_DIR}/joint_stats.cc
)
