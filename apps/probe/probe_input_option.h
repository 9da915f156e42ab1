// The options of every command that reads one probe of any layout (prefilter, sh, render,
// preview): --from, the read limits, --input-transfer and the mirror ball's --ball options, and
// the load itself (one line for a bad file, ball options refused for other layouts).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "ball_option.h"
#include "probe/core/error.h"
#include "probe/layout/probe_file.h"
#include "quiet_stderr.h"
#include "read_limits_option.h"
#include "transfer_option.h"

namespace probe::cli {

struct ProbeInputOption {
  std::string from = "auto";
  ReadLimitOptions read;
  InputTransferOption transfer;
  BallOption ball;

  void add(CLI::App& cmd) {
    cmd.add_option("--from", from, "the probe's layout (default: detected)")->capture_default_str();
    read.add(cmd);
    transfer.add(cmd);
    ball.add(cmd, false);
  }

  // The load options, checked before anything is read.
  ProbeLoadOptions options() const {
    ProbeLoadOptions load;
    if (from != "auto") {
      load.format = parseProbeFormat(from);
      if (!load.format) throw Error("--from " + from + ": use " + probeFormatChoices());
    }
    load.limits = read.limits();
    load.transfer = transfer.spec();
    ball.apply(load);
    return load;
  }

  // threads: the command's --threads (probe/core/parallel.h).
  LoadedProbe load(const std::string& input, const ProbeLoadOptions& options, int threads) const {
    LoadedProbe probe = [&] {
      QuietStderr silence;
      return loadProbe(input, options, threads);
    }();
    checkBallOptions(input, probe, options);
    return probe;
  }
};

}  // namespace probe::cli
