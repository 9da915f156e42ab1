#include "probe/core/error.h"

namespace probe {

std::string singleLine(const std::string& text) {
  std::string out;
  std::string line;
  auto flush = [&] {
    const auto first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos) {
      const auto last = line.find_last_not_of(" \t\r");
      if (!out.empty()) out += "; ";
      out += line.substr(first, last - first + 1);
    }
    line.clear();
  };
  for (char c : text) {
    if (c == '\n') {
      flush();
    } else {
      line += c;
    }
  }
  flush();
  return out;
}

std::string withoutPath(std::string message, const std::filesystem::path& file) {
  const std::string full = file.string(), name = file.filename().string();
  if (full == name || full.empty()) return message;
  for (auto at = message.find(full); at != std::string::npos; at = message.find(full, at)) {
    message.replace(at, full.size(), name);
    at += name.size();
  }
  return message;
}

namespace {
std::string compose(const std::string& file, const std::string& problem) {
  return file.empty() ? problem : file + ": " + problem;
}
}  // namespace

Error::Error(const std::string& problem, ErrorTopic topic)
    : std::runtime_error(singleLine(problem)), problem_(singleLine(problem)), topic_(topic) {}

Error::Error(const std::filesystem::path& file, const std::string& problem, ErrorTopic topic)
    : std::runtime_error(compose(file.string(), singleLine(problem))),
      file_(file.string()),
      problem_(singleLine(problem)),
      topic_(topic) {}

}  // namespace probe
