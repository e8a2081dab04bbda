# Tests of core/eval. Included from tests/CMakeLists.txt (after include(GoogleTest)).
add_executable(eval_tests
  ${CMAKE_CURRENT_LIST_DIR}/core/eval/gap_injection_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/eval/offline_fill_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/eval/error_stats_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/eval/joint_stats_test.cc
)
target_link_libraries(eval_tests PRIVATE skel_core GTest::gtest_main)
gtest_discover_tests(eval_tests DISCOVERY_TIMEOUT 60)
