#include "preview/gl/uniform_declarations.h"

namespace probe::preview::gl {

namespace {

bool identifierStart(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
bool identifierChar(char c) { return identifierStart(c) || (c >= '0' && c <= '9'); }

}  // namespace

std::set<std::string> declaredUniforms(const std::string& source) {
  // Tokens after each `uniform` keyword up to its `;`: every identifier followed (at bracket depth
  // 0) by `[`, `=`, `,` or `;` is a declared name; `{` starts a block, skipped.
  std::set<std::string> names;
  const std::size_t n = source.size();
  std::size_t i = 0;
  auto skipComment = [&]() {
    if (source.compare(i, 2, "//") == 0) {
      i = source.find('\n', i);
      if (i == std::string::npos) i = n;
      return true;
    }
    if (source.compare(i, 2, "/*") == 0) {
      i = source.find("*/", i + 2);
      i = i == std::string::npos ? n : i + 2;
      return true;
    }
    return false;
  };
  while (i < n) {
    if (skipComment()) continue;
    if (!identifierStart(source[i])) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < n && identifierChar(source[end])) ++end;
    const bool isUniform = source.compare(i, end - i, "uniform") == 0 && end - i == 7;
    i = end;
    if (!isUniform) continue;
    std::string last;
    int depth = 0;
    bool inInitialiser = false;
    while (i < n) {
      if (skipComment()) continue;
      const char c = source[i];
      if (identifierStart(c)) {
        std::size_t e = i;
        while (e < n && identifierChar(source[e])) ++e;
        if (depth == 0 && !inInitialiser) last = source.substr(i, e - i);
        i = e;
        continue;
      }
      ++i;
      if (c == '{') {  // a uniform block: its members are not uniforms of their own
        for (int braces = 1; i < n && braces > 0; ++i) {
          if (source[i] == '{') ++braces;
          if (source[i] == '}') --braces;
        }
        last.clear();
        continue;
      }
      const bool ends = c == '[' || c == '=' || c == ',' || c == ';';
      if (depth == 0 && ends && !inInitialiser && !last.empty()) {
        names.insert(last);
        last.clear();
      }
      if (c == '[' || c == '(') ++depth;
      if (c == ']' || c == ')') --depth;
      if (depth != 0 || c == '[' || c == ']') continue;
      if (c == '=') inInitialiser = true;
      if (c == ',') inInitialiser = false;
      if (c == ';') break;
    }
  }
  return names;
}

}  // namespace probe::preview::gl
