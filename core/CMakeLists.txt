# core/: the solver library. Eigen and the standard library only.
add_library(skel_core
  frame.cc
  frame_assembler.cc
  pose/horn.cc
  pose/segment_pose.cc
  predict/predictor.cc
  predict/predictor_settings.cc
  predict/ukf_predictor.cc
  predict/baselines.cc
  predict/internal/marker_context.cc
  io/c3d_reader.cc
  io/c3d_writer.cc
  io/internal/c3d_binary.cc
  io/recording_stats.cc
  io/marker_csv.cc
  io/segment_csv.cc
  solver/solver.cc
  solver/skeleton.cc
  markerset/markerset.cc
  synth/procedural_performer.cc
)
target_include_directories(skel_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skel_core PUBLIC Eigen3::Eigen)

include(predict/sources.cmake)
include(eval/sources.cmake)
include(joints/sources.cmake)
include(synth/sources.cmake)
