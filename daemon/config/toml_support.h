// What the TOML configuration loaders of daemon/config share: one-line errors naming the source
// and the key, and reading and parsing a file. Internal to daemon/config (includes toml++).
#pragma once

#include <toml++/toml.h>

#include <string>
#include <string_view>

namespace skel::config::internal {

// Throws ConfigError "SOURCE: KEY: PROBLEM".
[[noreturn]] void Fail(const std::string& source, const std::string& key,
                       const std::string& problem);
// "string", "integer", ...: for messages.
std::string TypeName(const toml::node& node);
// Parses TOML text; a syntax error becomes ConfigError "SOURCE:LINE:COLUMN: description".
toml::table ParseToml(std::string_view text, const std::string& source);
// The whole file; ConfigError "PATH: cannot open the WHAT file" when it cannot be read.
std::string ReadConfigFile(const std::string& path, const std::string& what);

}  // namespace skel::config::internal
