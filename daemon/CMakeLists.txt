# daemon/: the service. For now its configuration loaders, which tools/ shares.
add_library(skel_config config/markerset_loader.cc config/bvh_mapping_loader.cc
  config/toml_support.cc)
target_link_libraries(skel_config PUBLIC skel_core PRIVATE tomlplusplus::tomlplusplus)
