include(GoogleTest)

# core/ tests: Eigen and the standard library only, so the sanitizer build can run them alone.
add_executable(core_tests
  core/io/c3d_binary_test.cc
  core/io/c3d_roundtrip_test.cc
  core/io/c3d_malformed_test.cc
  core/io/c3d_real_files_test.cc
  core/markerset/markerset_test.cc
  core/synth/procedural_performer_test.cc
  core/pose/horn_test.cc
)
target_link_libraries(core_tests PRIVATE skel_core GTest::gtest_main)
target_compile_definitions(core_tests PRIVATE SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

# Predictors and solver; alloc_counter.cc replaces the global allocation functions, so it goes
# only into executables that count allocations.
add_executable(solver_tests
  core/predict/predictor_test.cc
  core/predict/frame_assembler_test.cc
  core/pose/segment_pose_test.cc
  core/solver/skeleton_test.cc
  support/alloc_counter.cc
)
target_link_libraries(solver_tests PRIVATE skel_core GTest::gtest_main)
gtest_discover_tests(solver_tests DISCOVERY_TIMEOUT 60)

if(NOT SKEL_CORE_ONLY)
  add_executable(config_tests config/markerset_loader_test.cc)
  target_link_libraries(config_tests PRIVATE skel_config GTest::gtest_main)
  target_compile_definitions(config_tests PRIVATE
    SKEL_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
  gtest_discover_tests(config_tests DISCOVERY_TIMEOUT 60)

  add_executable(solver_real_tests solver/solver_real_test.cc support/alloc_counter.cc)
  target_link_libraries(solver_real_tests PRIVATE skel_config GTest::gtest_main)
  target_compile_definitions(solver_real_tests PRIVATE
    SKEL_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
  gtest_discover_tests(solver_real_tests DISCOVERY_TIMEOUT 60)

  find_package(benchmark REQUIRED CONFIG)
  add_executable(predictor_bench bench/predictor_bench.cc)
  target_link_libraries(predictor_bench PRIVATE skel_core benchmark::benchmark)
  add_executable(filter_noise_sweep bench/filter_noise_sweep.cc)
  target_link_libraries(filter_noise_sweep PRIVATE skel_core)

  # The real `skel` program, checked by an independent C3D reader written in Python.
  find_program(SKEL_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  add_test(NAME skel_tool_checks
    COMMAND ${SKEL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/skel_tool_checks.py
            --skel $<TARGET_FILE:skel> --config ${PROJECT_SOURCE_DIR}/config
            --shared ${SKEL_SHARED_DATA_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/tool_checks)
endif()

include(predict_tests.cmake)
include(eval_tests.cmake)
include(joints_tests.cmake)
include(synth_tests.cmake)
