# core/synth: BVH reading and the BVH-driven synthetic performer. Included from
# core/CMakeLists.txt after skel_core is defined.
target_sources(skel_core PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/bvh.cc
)
