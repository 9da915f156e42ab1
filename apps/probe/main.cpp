// `probe`: HDR light probes from the command line. Thin: parse, call the library, report.
#include <cstdio>
#include <exception>
#include <map>

#include "commands.h"
#include "hints.h"
#include "probe/core/error.h"
#include "probe/core/parallel.h"
#include "probe/version.h"

int main(int argc, char** argv) {
  CLI::App app{
      "probe " PROBE_VERSION_STRING
      ": build HDR light probes from bracketed photos, convert their layouts, preview them",
      "probe"};
  app.set_version_flag("--version", "probe " PROBE_VERSION_STRING);
  app.require_subcommand(1);
  app.fallthrough(false);

  std::map<const CLI::App*, probe::cli::Command> commands;
  auto add = [&](probe::cli::Command (*registerCommand)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    probe::cli::Command run = registerCommand(app);
    commands[app.get_subcommands({}).at(before)] = std::move(run);
  };
  add(probe::cli::addInfoCommand);
  add(probe::cli::addAssembleCommand);
  add(probe::cli::addConvertCommand);
  add(probe::cli::addSimulateCommand);
  add(probe::cli::addRenderCommand);
  add(probe::cli::addPreviewCommand);
  add(probe::cli::addPrefilterCommand);
  add(probe::cli::addShCommand);
  add(probe::cli::addDfgCommand);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "probe: %s (see probe --help)\n", e.what());
    return 2;
  }

  try {
    for (const CLI::App* sub : app.get_subcommands()) {
      // One job per process: the command's --threads also sizes the process-wide pools of the
      // libraries it calls (OpenCV's loops, OpenEXR's codec threads), so that N means N.
      if (const CLI::Option* threads = sub->get_option_no_throw("--threads"))
        probe::setProcessThreads(threads->as<int>());
      if (auto it = commands.find(sub); it != commands.end()) return it->second();
    }
  } catch (const probe::Error& e) {
    std::fprintf(stderr, "probe: %s\n", probe::cli::withHint(e).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probe: internal error: %s\n", e.what());
    return 3;
  }
  return 2;
}
