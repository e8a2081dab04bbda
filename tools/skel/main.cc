// skel: the command-line tool of skeletond (inspect, synth; later solve, eval, replay, ...).
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "tools/skel/commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "skel: offline and operator tools for skeletond, the real-time skeleton reconstruction "
      "service for optical motion capture"};
  app.require_subcommand(1);
  skel::tools::RegisterInspect(app);
  skel::tools::RegisterSynth(app);
  skel::tools::RegisterSolve(app);
  skel::tools::RegisterEval(app);
  skel::tools::RegisterJoints(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "skel: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
