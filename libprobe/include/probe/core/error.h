// probe::Error: the one exception type for user-facing failures (bad files, bad values).
// Programming mistakes are asserts, not Errors. what() is always a single line of the form
// "FILE: problem" (or just "problem" when no file is involved), ready to print as it is.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace probe {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& problem);
  Error(const std::filesystem::path& file, const std::string& problem);

  // The file the problem is about; empty when none.
  const std::string& file() const noexcept { return file_; }
  // The problem alone, without the file name.
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string problem_;
};

// Joins the lines of a multi-line library message into one line ("a; b"), trimming blanks.
std::string singleLine(const std::string& text);

}  // namespace probe
