# core/: the solver library. Eigen and the standard library only.
add_library(skel_core
  io/c3d_reader.cc
  io/c3d_writer.cc
  io/internal/c3d_binary.cc
  io/recording_stats.cc
  markerset/markerset.cc
  synth/procedural_performer.cc
)
target_include_directories(skel_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skel_core PUBLIC Eigen3::Eigen)
