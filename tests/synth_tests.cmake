# Tests of core/synth (BVH reader, BVH performer, occlusion planner) and core/io/joint_csv.
# Included from tests/CMakeLists.txt (after include(GoogleTest)). The real-file tests skip when
# ../shared/data/bvh is absent; the mapping-file loader is tested only with daemon/ (not in the
# core-only sanitizer build).
add_executable(synth_tests
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/bvh_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/bvh_performer_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/bvh_real_files_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/occlusion_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/synth/joint_csv_test.cc
)
target_link_libraries(synth_tests PRIVATE skel_core GTest::gtest_main)
target_compile_definitions(synth_tests PRIVATE SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
if(NOT SKEL_CORE_ONLY)
  target_sources(synth_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/core/synth/bvh_mapping_loader_test.cc)
  target_link_libraries(synth_tests PRIVATE skel_config)
endif()
# Prefixed, so that `ctest -R synth` selects them.
gtest_discover_tests(synth_tests TEST_PREFIX "synth." DISCOVERY_TIMEOUT 60)
