# Tests of core/synth and core/io/joint_csv. Included from tests/CMakeLists.txt (after
# include(GoogleTest)).
add_executable(synth_tests
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/bvh_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/occlusion_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/joint_csv_test.cc
)
target_link_libraries(synth_tests PRIVATE skel_core GTest::gtest_main)
target_compile_definitions(synth_tests PRIVATE SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
# Prefixed, so that `ctest -R synth` selects them.
gtest_discover_tests(synth_tests TEST_PREFIX "synth." DISCOVERY_TIMEOUT 60)
