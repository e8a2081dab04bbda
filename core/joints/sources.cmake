# core/joints: joint centres of rotation (DESIGN section 3.3).
# Included from core/CMakeLists.txt after skel_core is defined.
target_sources(skel_core PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cor_estimator.cc)
target_sources(skel_core PRIVATE ${CMAKE_CURRENT_LIST_DIR}/joint_tracker.cc)
