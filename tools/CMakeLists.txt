# tools/: the `skel` command-line program.
add_executable(skel
  skel/main.cc
  skel/inspect_command.cc
  skel/synth_command.cc
  skel/solve_command.cc
  skel/eval_command.cc
  skel/joints_command.cc
)
target_link_libraries(skel PRIVATE skel_core skel_config CLI11::CLI11)
target_compile_definitions(skel PRIVATE
  SKEL_DEFAULT_MARKERSET="${PROJECT_SOURCE_DIR}/config/markersets/phasespace-47.toml")
