// The `probe` command's subcommands: each registers its options on the CLI11 app and returns
// the function that runs it (an exit code: 0 success, 1 a file or value was bad).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace probe::cli {

using Command = std::function<int()>;

Command addInfoCommand(CLI::App& app);
Command addAssembleCommand(CLI::App& app);
Command addSimulateCommand(CLI::App& app);
Command addConvertCommand(CLI::App& app);
Command addRenderCommand(CLI::App& app);
Command addPreviewCommand(CLI::App& app);
Command addPrefilterCommand(CLI::App& app);
Command addShCommand(CLI::App& app);
Command addDfgCommand(CLI::App& app);

}  // namespace probe::cli
