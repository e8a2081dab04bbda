// The subcommands of `skel`. Each Register* adds its subcommand to the app; the callback runs it
// and throws std::runtime_error (one line) on bad input, which main() prints and exits 1 on.
#pragma once

namespace CLI {
class App;
}

namespace skel::tools {

void RegisterInspect(CLI::App& app);
void RegisterSynth(CLI::App& app);
void RegisterSolve(CLI::App& app);
void RegisterEval(CLI::App& app);
void RegisterJoints(CLI::App& app);

}  // namespace skel::tools
