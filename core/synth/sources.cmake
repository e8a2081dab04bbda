# core/synth: BVH reading, occlusion gaps and the BVH-driven synthetic performer;
# core/io/joint_csv.cc (the joints CSV of `skel synth` and `skel solve`). Included from
# core/CMakeLists.txt after skel_core is defined.
target_sources(skel_core PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/bvh.cc
  ${CMAKE_CURRENT_LIST_DIR}/bvh_performer.cc
  ${CMAKE_CURRENT_LIST_DIR}/occlusion.cc
  ${CMAKE_CURRENT_LIST_DIR}/../io/joint_csv.cc
)
