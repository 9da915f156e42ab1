// Shader loading: #include expansion, errors reported with the file and line they are in, and
// uniforms validated by name.
#include <gtest/gtest.h>

#include <map>

#include "gl_fixture.h"
#include "preview/gl/draw.h"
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

TEST_F(GlTest, ADeclaredButInactiveUniformIsSkippedAndAMisspeltOneThrows) {
  // `unused` is declared but the optimiser drops it (as a variant's #if or a driver may): setting
  // it is GL's location -1, a no-op. A name no source declares is a typo and throws, through
  // Program::set and through Draw's sampler binding alike.
  Program p(fakeTree({{"a.vert", kVertex},
                      {"a.frag",
                       "#version 330 core\nuniform float gain;\nuniform float unused;\n"
                       "uniform sampler2D image;\nout vec4 c;\n"
                       "void main() { c = vec4(gain) * texture(image, vec2(0.5)); }\n"}}));
  EXPECT_FALSE(p.has("unused"));
  EXPECT_TRUE(p.declares("unused"));
  EXPECT_EQ(p.location("unused"), -1);
  preview::gl::Draw draw(p);
  EXPECT_NO_THROW(draw.set("unused", 1.0f).set("gain", 2.0f));
  EXPECT_NO_THROW(draw.texture("image", 0));
  EXPECT_EQ(draw.nextUnit(), 1);
  for (const char* typo : {"gian", "imgae"}) {
    try {
      if (std::string(typo) == "imgae")
        draw.texture(typo, 0);
      else
        draw.set(typo, 1.0f);
      ADD_FAILURE() << typo << ": no throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(typo), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(draw.nextUnit(), 1) << "a failed binding takes no unit";
}

TEST(ShaderSource, DeclaredUniformsAreFoundInEveryForm) {
  const auto names = preview::gl::declaredUniforms(
      "#version 330 core\n"
      "// uniform float commentedOut;\n"
      "/* uniform float alsoCommentedOut; */\n"
      "uniform vec3 taps[kTaps];\n"
      "uniform highp float a, b[2], c;\n"
      "uniform float withDefault = 1.0, next;\n"
      "layout(std140) uniform Block { float member; } block;\n"
      "#ifdef NEVER\nuniform samplerCube inAnIf;\n#endif\n"
      "float notAUniform;\nuniformish float nor;\n");
  const std::set<std::string> expected = {"taps",        "a",    "b",     "c",
                                          "withDefault", "next", "block", "inAnIf"};
  EXPECT_EQ(names, expected) << ::testing::PrintToString(names);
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
