#include "daemon/config/bvh_mapping_loader.h"

#include <toml++/toml.h>

#include <cmath>

#include "daemon/config/toml_support.h"

namespace skel::config {
namespace {

using internal::Fail;
using internal::TypeName;

std::string String(const toml::node& node, const std::string& source, const std::string& key) {
  if (!node.is_string()) Fail(source, key, "must be a string, not " + TypeName(node));
  return node.as_string()->get();
}

// Fills `names` (indexed like `known`) from the table at `key`; every entry must be known.
template <std::size_t N, typename Known, typename NameOf>
void ReadTable(const toml::table& root, const char* key, const std::array<Known, N>& known,
               NameOf name_of, bool all_required, std::array<std::string, N>* names,
               const std::string& source) {
  const toml::node* node = root.get(key);
  if (node == nullptr) {
    if (all_required) Fail(source, key, "missing");
    return;
  }
  if (!node->is_table()) Fail(source, key, "must be a table, not " + TypeName(*node));
  std::array<bool, N> seen{};
  for (const auto& [k, value] : *node->as_table()) {
    const std::string full = std::string(key) + "." + std::string(k.str());
    std::size_t index = N;
    for (std::size_t i = 0; i < N; ++i) {
      if (name_of(known[i]) == k.str()) index = i;
    }
    if (index == N) {
      std::string list;
      for (const auto& item : known) list += (list.empty() ? "" : " ") + std::string(name_of(item));
      Fail(source, full, "unknown name (expected one of " + list + ")");
    }
    (*names)[index] = String(value, source, full);
    if ((*names)[index].empty()) Fail(source, full, "must name a BVH joint");
    seen[index] = true;
  }
  if (all_required) {
    for (std::size_t i = 0; i < N; ++i) {
      if (!seen[i])
        Fail(source, std::string(key) + "." + std::string(name_of(known[i])), "missing");
    }
  }
}

}  // namespace

synth::BvhMapping ParseBvhMapping(std::string_view toml_text, const std::string& source) {
  const toml::table root = internal::ParseToml(toml_text, source);
  for (const auto& [key, value] : root) {
    const std::string_view k = key.str();
    if (k != "name" && k != "base" && k != "mm_per_unit" && k != "up" && k != "skip_frames" &&
        k != "segments" && k != "joints") {
      Fail(source, std::string(k),
           "unknown key (expected name, base, mm_per_unit, up, skip_frames, segments, joints)");
    }
  }
  synth::BvhMapping mapping;
  const bool has_base = root.contains("base");
  if (has_base) {
    const std::string base = String(*root.get("base"), source, "base");
    const auto built_in = synth::FindBuiltInBvhMapping(base);
    if (!built_in) {
      std::string list;
      for (const auto& m : synth::BuiltInBvhMappings()) list += (list.empty() ? "" : " ") + m.name;
      Fail(source, "base",
           "unknown built-in mapping '" + base + "' (expected one of " + list + ")");
    }
    mapping = *built_in;
  }
  if (!root.contains("name")) Fail(source, "name", "missing");
  mapping.name = String(*root.get("name"), source, "name");
  if (const toml::node* unit = root.get("mm_per_unit")) {
    if (!unit->is_number()) Fail(source, "mm_per_unit", "must be a number, not " + TypeName(*unit));
    const double v = unit->is_integer() ? static_cast<double>(unit->as_integer()->get())
                                        : unit->as_floating_point()->get();
    if (!(v > 0.0 && std::isfinite(v))) Fail(source, "mm_per_unit", "must be positive");
    mapping.mm_per_unit = v;
  } else if (!has_base) {
    Fail(source, "mm_per_unit", "missing");
  }
  if (const toml::node* up = root.get("up")) {
    const std::string axis = String(*up, source, "up");
    if (axis != "x" && axis != "y" && axis != "z")
      Fail(source, "up", "must be \"x\", \"y\" or \"z\"");
    mapping.up_axis = axis[0];
  } else if (!has_base) {
    Fail(source, "up", "missing");
  }
  if (const toml::node* skip = root.get("skip_frames")) {
    if (!skip->is_integer())
      Fail(source, "skip_frames", "must be an integer, not " + TypeName(*skip));
    const auto v = skip->as_integer()->get();
    if (v < 0 || v > 1000000) Fail(source, "skip_frames", "must be in 0..1000000");
    mapping.skip_frames = static_cast<int>(v);
  }
  ReadTable(
      root, "segments", kSegmentNames, [](std::string_view n) { return n; }, !has_base,
      &mapping.segment_bone, source);
  ReadTable(
      root, "joints", kStandardJoints, [](const StandardJoint& j) { return j.name; }, !has_base,
      &mapping.joint_centre, source);
  return mapping;
}

synth::BvhMapping LoadBvhMapping(const std::string& path) {
  return ParseBvhMapping(internal::ReadConfigFile(path, "BVH mapping"), path);
}

}  // namespace skel::config
