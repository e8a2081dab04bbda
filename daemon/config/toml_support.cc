#include "daemon/config/toml_support.h"

#include <fstream>
#include <sstream>

#include "daemon/config/markerset_loader.h"

namespace skel::config::internal {

void Fail(const std::string& source, const std::string& key, const std::string& problem) {
  throw ConfigError(source + ": " + key + ": " + problem);
}

std::string TypeName(const toml::node& node) {
  std::ostringstream os;
  os << node.type();
  return os.str();
}

toml::table ParseToml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(source + ":" + std::to_string(where.line) + ":" +
                      std::to_string(where.column) + ": " + std::string(e.description()));
  }
}

std::string ReadConfigFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the " + what + " file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace skel::config::internal
