# Tests and benchmark of core/predict. Included from tests/CMakeLists.txt (after
# include(GoogleTest)). tests/support/alloc_counter.cc replaces the global allocation functions,
# so it is linked only into these executables.
add_executable(predict_tests
  ${CMAKE_CURRENT_LIST_DIR}/core/predict/marker_filter_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/predict/vtm_model_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/core/predict/chi_square_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter.cc
  ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter_test.cc
)
target_link_libraries(predict_tests PRIVATE skel_core GTest::gtest_main)
gtest_discover_tests(predict_tests DISCOVERY_TIMEOUT 60)

if(NOT SKEL_CORE_ONLY)
  find_package(benchmark REQUIRED CONFIG)
  add_executable(marker_filter_bench
    ${CMAKE_CURRENT_LIST_DIR}/bench/marker_filter_bench.cc
    ${CMAKE_CURRENT_LIST_DIR}/support/alloc_counter.cc
  )
  target_link_libraries(marker_filter_bench PRIVATE skel_core benchmark::benchmark)
endif()
