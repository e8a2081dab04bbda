# Tests of core/joints. Included from tests/CMakeLists.txt (after include(GoogleTest)).
# tests/support/alloc_counter.cc replaces the global allocation functions.
add_executable(joints_tests
  ${CMAKE_CURRENT_LIST_DIR}/core/joints/cor_estimator_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter.cc
)
target_link_libraries(joints_tests PRIVATE skel_core GTest::gtest_main)
gtest_discover_tests(joints_tests DISCOVERY_TIMEOUT 60)
