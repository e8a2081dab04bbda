include(GoogleTest)

# core/ tests: Eigen and the standard library only, so the sanitizer build can run them alone.
add_executable(core_tests
  core/io/c3d_binary_test.cc
  core/io/c3d_roundtrip_test.cc
  core/io/c3d_malformed_test.cc
  core/io/c3d_real_files_test.cc
  core/markerset/markerset_test.cc
  core/synth/procedural_performer_test.cc
)
target_link_libraries(core_tests PRIVATE skel_core GTest::gtest_main)
target_compile_definitions(core_tests PRIVATE SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

if(NOT SKEL_CORE_ONLY)
  add_executable(config_tests config/markerset_loader_test.cc)
  target_link_libraries(config_tests PRIVATE skel_config GTest::gtest_main)
  target_compile_definitions(config_tests PRIVATE
    SKEL_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" SKEL_SHARED_DATA_DIR="${SKEL_SHARED_DATA_DIR}")
  gtest_discover_tests(config_tests DISCOVERY_TIMEOUT 60)

  # The real `skel` program, checked by an independent C3D reader written in Python.
  find_program(SKEL_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  add_test(NAME skel_tool_checks
    COMMAND ${SKEL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/skel_tool_checks.py
            --skel $<TARGET_FILE:skel> --config ${PROJECT_SOURCE_DIR}/config
            --shared ${SKEL_SHARED_DATA_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/tool_checks)
endif()
