// The `probe` command's words for a library Error: the message, plus the flag that lets the user
// say what was missing (the library's messages name no flags; Error::topic() says what it is
// about).
#pragma once

#include <string>

#include "probe/core/error.h"

namespace probe::cli {

inline const char* flagHint(ErrorTopic topic) {
  switch (topic) {
    case ErrorTopic::None:
      return "";
    case ErrorTopic::MirrorBallCircle:
      return "give its circle with --ball cx,cy,r";
    case ErrorTopic::SourceLayout:
      return "say which with --from LAYOUT";
    case ErrorTopic::DiscLayout:
      return "say --from angular or --from mirrorball";
    case ErrorTopic::BallCircle:
      return "--ball is for --from mirrorball";
    case ErrorTopic::TargetLayout:
      return "say which with --to LAYOUT";
    case ErrorTopic::OutputSize:
      return "see --size";
    case ErrorTopic::Mipmaps:
      return "--mips needs --to ktx2";
    case ErrorTopic::ExposureTimes:
      return "give --times or --list";
    case ErrorTopic::BitDepth:
      return "see --bits";
    case ErrorTopic::ExposureOrder:
      return "fix the times, or skip this check with --no-time-check";
  }
  return "";
}

// "FILE: problem: hint" (or the message alone when there is no hint).
inline std::string withHint(const Error& e) {
  const std::string hint = flagHint(e.topic());
  return hint.empty() ? std::string(e.what()) : std::string(e.what()) + ": " + hint;
}

}  // namespace probe::cli
