#include "daemon/config/markerset_loader.h"

#include <toml++/toml.h>

#include "daemon/config/toml_support.h"

namespace skel::config {
namespace {

using internal::Fail;
using internal::TypeName;

void CheckKeys(const toml::table& table, std::initializer_list<std::string_view> allowed,
               const std::string& source, const std::string& where) {
  for (const auto& [key, value] : table) {
    bool known = false;
    for (auto a : allowed) known = known || key.str() == a;
    if (!known) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      Fail(source, where.empty() ? std::string(key.str()) : where + "." + std::string(key.str()),
           "unknown key (expected " + list + ")");
    }
  }
}

std::string RequiredString(const toml::table& table, std::string_view key,
                           const std::string& source, const std::string& where) {
  const toml::node* node = table.get(key);
  const std::string full = where.empty() ? std::string(key) : where + "." + std::string(key);
  if (node == nullptr) Fail(source, full, "missing");
  if (!node->is_string()) Fail(source, full, "must be a string, not " + TypeName(*node));
  return node->as_string()->get();
}

const toml::array& RequiredArray(const toml::table& table, std::string_view key,
                                 const std::string& source, const std::string& where) {
  const toml::node* node = table.get(key);
  const std::string full = where.empty() ? std::string(key) : where + "." + std::string(key);
  if (node == nullptr) Fail(source, full, "missing");
  if (!node->is_array()) Fail(source, full, "must be an array, not " + TypeName(*node));
  return *node->as_array();
}

const toml::table& TableAt(const toml::array& array, std::size_t i, const std::string& source,
                           const std::string& key) {
  if (!array[i].is_table()) {
    Fail(source, key, "must be a table ([[...]]), not " + TypeName(array[i]));
  }
  return *array[i].as_table();
}

MarkerSetSpec ReadSpec(const toml::table& root, const std::string& source) {
  CheckKeys(root, {"name", "version", "description", "segments", "joints"}, source, "");
  MarkerSetSpec spec;
  spec.name = RequiredString(root, "name", source, "");
  if (const toml::node* v = root.get("version")) {
    if (!v->is_integer()) Fail(source, "version", "must be an integer, not " + TypeName(*v));
    spec.version = static_cast<int>(v->as_integer()->get());
  }
  if (const toml::node* d = root.get("description")) {
    if (!d->is_string()) Fail(source, "description", "must be a string");
    spec.description = d->as_string()->get();
  }
  const toml::array& segments = RequiredArray(root, "segments", source, "");
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const std::string key = "segments[" + std::to_string(s) + "]";
    const toml::table& t = TableAt(segments, s, source, key);
    CheckKeys(t, {"name", "markers"}, source, key);
    MarkerSetSpec::SegmentSpec seg;
    seg.name = RequiredString(t, "name", source, key);
    const toml::array& markers = RequiredArray(t, "markers", source, key);
    for (std::size_t m = 0; m < markers.size(); ++m) {
      const std::string mkey = key + ".markers[" + std::to_string(m) + "]";
      const toml::node& node = markers[m];
      if (node.is_integer()) {
        const auto id = node.as_integer()->get();
        if (id < 0 || id > 1000000)
          Fail(source, mkey, "marker id " + std::to_string(id) + " is out of range 0..1000000");
        seg.markers.push_back({static_cast<int>(id), {}});
      } else if (node.is_string()) {
        seg.markers.push_back({std::nullopt, node.as_string()->get()});
      } else {
        Fail(source, mkey,
             "a marker is a label (string) or an id (integer), not " + TypeName(node));
      }
    }
    spec.segments.push_back(std::move(seg));
  }
  if (root.contains("joints")) {
    const toml::array& joints = RequiredArray(root, "joints", source, "");
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::string key = "joints[" + std::to_string(j) + "]";
      const toml::table& t = TableAt(joints, j, source, key);
      CheckKeys(t, {"name", "parent", "child"}, source, key);
      spec.joints.push_back({RequiredString(t, "name", source, key),
                             RequiredString(t, "parent", source, key),
                             RequiredString(t, "child", source, key)});
    }
  }
  return spec;
}

}  // namespace

MarkerSet ParseMarkerSet(std::string_view toml_text, const std::string& source) {
  const toml::table root = internal::ParseToml(toml_text, source);
  const MarkerSetSpec spec = ReadSpec(root, source);
  try {
    return MarkerSet::Build(spec);
  } catch (const MarkerSetError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

MarkerSet LoadMarkerSet(const std::string& path) {
  return ParseMarkerSet(internal::ReadConfigFile(path, "marker-set"), path);
}

}  // namespace skel::config
