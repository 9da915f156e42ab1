// Shader loading: #include expansion, errors reported with the file and line they are in, and
// uniforms validated by name.
#include <gtest/gtest.h>

#include <map>

#include "gl_fixture.h"
#include "preview/gl/program.h"
#include "probe/core/error.h"

namespace probe::test {
namespace {

using preview::gl::Program;
using preview::gl::ProgramSources;

ProgramSources fakeTree(std::map<std::string, std::string> files) {
  ProgramSources s;
  s.vertex = "a.vert";
  s.fragment = "a.frag";
  s.resolver = [files](const std::string& path) -> std::optional<std::string> {
    auto it = files.find(path);
    if (it == files.end()) return std::nullopt;
    return it->second;
  };
  return s;
}

const char* kVertex = "#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n";

std::string errorOf(const ProgramSources& s) {
  try {
    Program p(s);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(GlTest, ACompileErrorNamesTheFileAndLine) {
  const std::string message = errorOf(fakeTree(
      {{"a.vert", kVertex},
       {"a.frag",
        "#version 330 core\nout vec4 c;\nvoid main() {\n  c = vec4(undeclaredThing);\n}\n"}}));
  EXPECT_NE(message.find("a.frag:4"), std::string::npos) << message;
  EXPECT_NE(message.find("undeclaredThing"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
}

TEST_F(GlTest, AnErrorInAnIncludedFileNamesThatFile) {
  const std::string message = errorOf(
      fakeTree({{"a.vert", kVertex},
                {"lib/helper.glsl", "// a helper\nfloat helper() {\n  return missingValue;\n}\n"},
                {"a.frag",
                 "#version 330 core\n#include \"lib/helper.glsl\"\nout vec4 c;\nvoid main() { c = "
                 "vec4(helper()); }\n"}}));
  EXPECT_NE(message.find("lib/helper.glsl:3"), std::string::npos) << message;
}

TEST_F(GlTest, LinesAfterAnIncludeKeepTheirNumbers) {
  const std::string message =
      errorOf(fakeTree({{"a.vert", kVertex},
                        {"lib/ok.glsl", "float ok() {\n  return 1.0;\n}\n"},
                        {"a.frag",
                         "#version 330 core\n#include \"lib/ok.glsl\"\nout vec4 c;\nvoid main() "
                         "{\n  c = vec4(ok() + nope);\n}\n"}}));
  EXPECT_NE(message.find("a.frag:5"), std::string::npos) << message;
}

TEST_F(GlTest, AMissingIncludeIsReportedWhereItIsAsked) {
  const std::string message = errorOf(
      fakeTree({{"a.vert", kVertex},
                {"a.frag", "#version 330 core\n\n#include \"lib/none.glsl\"\nvoid main() {}\n"}}));
  EXPECT_NE(message.find("a.frag:3"), std::string::npos) << message;
  EXPECT_NE(message.find("lib/none.glsl"), std::string::npos) << message;
}

TEST_F(GlTest, AnUnknownUniformNameThrows) {
  Program p(fakeTree({{"a.vert", kVertex},
                      {"a.frag",
                       "#version 330 core\nuniform float gain;\nout vec4 c;\nvoid main() { c = "
                       "vec4(gain); }\n"}}));
  EXPECT_TRUE(p.has("gain"));
  EXPECT_NO_THROW(p.location("gain"));
  try {
    p.location("gian");
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gian"), std::string::npos) << e.what();
  }
}

TEST_F(GlTest, EveryEmbeddedShaderOfTheRendererCompiles) {
  // The fixture built the renderer, which compiles every program: reaching here is the check,
  // and the embedded tree must hold the library files the programs include.
  for (const char* path : {"lib/color.glsl", "lib/tonemap.glsl", "lib/materials.glsl",
                           "lib/bloom.glsl", "composite.frag", "mesh.frag", "skybox.frag"})
    EXPECT_TRUE(preview::gl::embeddedShader(path).has_value()) << path;
}

}  // namespace
}  // namespace probe::test
