// probe::Error: the one exception type for user-facing failures (bad files, bad values).
// Programming mistakes are asserts, not Errors. what() is always a single line of the form
// "FILE: problem" (or just "problem" when no file is involved), ready to print as it is.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace probe {

// What an Error is about, where a front end has a way for the user to say it (the `probe`
// command adds its own flag hint from this; the library's messages name no flags).
enum class ErrorTopic {
  None,
  MirrorBallCircle,  // no mirror ball was found: give its circle
  SourceLayout,      // the input's layout could not be decided: say it
  DiscLayout,        // a disc that may be an angular map or a mirror ball: say which
  BallCircle,        // a ball circle was given for a layout that has none
  TargetLayout,      // the output's layout could not be decided or does not fit the file
  OutputSize,        // the output size is out of range or does not fit the layout
  Mipmaps,           // mip levels were asked for an output that cannot hold them
  ExposureTimes,     // an image has no exposure time: give the times
  BitDepth,          // a code bit depth other than 8 or 16
  ExposureOrder,     // the exposure times contradict the images: the check can be skipped
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& problem, ErrorTopic topic = ErrorTopic::None);
  Error(const std::filesystem::path& file, const std::string& problem,
        ErrorTopic topic = ErrorTopic::None);

  ErrorTopic topic() const noexcept { return topic_; }

  // The file the problem is about; empty when none.
  const std::string& file() const noexcept { return file_; }
  // The problem alone, without the file name.
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string problem_;
  ErrorTopic topic_ = ErrorTopic::None;
};

// Joins the lines of a multi-line library message into one line ("a; b"), trimming blanks.
std::string singleLine(const std::string& text);

// A library's message with every copy of the file's full path shortened to its name (the
// Error that carries the message names the file first already).
std::string withoutPath(std::string message, const std::filesystem::path& file);

}  // namespace probe
