// The uniform declarations read from a GLSL source (apps/preview/gl/uniform_declarations.h): any
// text ends in a set of names, each a GLSL identifier that occurs in the text; nothing else.
#include <cstdlib>
#include <string>

#include "fuzz_common.h"
#include "preview/gl/uniform_declarations.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const std::string& name : probe::preview::gl::declaredUniforms(text)) {
    if (name.empty() || (name[0] >= '0' && name[0] <= '9')) std::abort();
    for (const char c : name)
      if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
        std::abort();
    if (text.find(name) == std::string::npos) std::abort();
  }
  return 0;
}
