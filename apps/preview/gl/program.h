// GLSL programs built from the files of shaders/ (embedded at build time), owned and validated.
// Shader files may `#include "lib/x.glsl"`; each file is included once, and `#line` directives
// keep line numbers, so a compile error is reported as "composite.frag:12: error ..." with the
// file the line is in. Uniforms are looked up once at link time. Setting a name that no source of
// the program declares throws, so a typo fails loudly instead of silently drawing with a default;
// a declared uniform that this variant (or this driver's optimiser) left inactive is set as GL
// sets location -1: not at all.
#pragma once

#include <epoxy/gl.h>

#include <functional>
#include <glm/glm.hpp>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "preview/gl/objects.h"
#include "preview/gl/uniform_declarations.h"

namespace probe::preview::gl {

// Finds a shader file's text by its path relative to shaders/; nothing when there is none.
using ShaderResolver = std::function<std::optional<std::string>(const std::string& path)>;

// The embedded shaders/ tree.
std::optional<std::string> embeddedShader(const std::string& path);

struct ProgramSources {
  std::string vertex;                // path of the vertex shader, e.g. "fullscreen.vert"
  std::string fragment;              // path of the fragment shader
  std::vector<std::string> defines;  // "NAME" or "NAME VALUE", inserted after #version
  // Files provided at run time (generated code such as OpenColorIO's), looked up before the
  // embedded tree.
  std::map<std::string, std::string> extraFiles;
  ShaderResolver resolver;  // default: the embedded tree
};

// Expands #include lines of one shader file into a single source with #line directives; the
// file names in `files` are indexed by the source-string numbers the #line directives use.
std::string preprocessShader(const std::string& path, const ProgramSources& sources,
                             std::vector<std::string>& files);

// Rewrites a driver's info log so that "0:12(3): error" (Mesa) or "0(12) : error" (NVIDIA)
// name the file: "composite.frag:12:3: error". One line, entries joined by "; ".
std::string describeShaderLog(const std::string& log, const std::vector<std::string>& files);

class Program {
 public:
  Program() = default;
  explicit Program(const ProgramSources& sources);  // compiles and links; throws probe::Error

  GLuint get() const noexcept { return program_.get(); }
  void use() const { glUseProgram(program_.get()); }
  const std::string& name() const noexcept { return name_; }

  // Whether the linked program uses the uniform (GL's active uniforms).
  bool has(const std::string& uniform) const { return uniforms_.count(uniform) != 0; }
  // Its location; -1 for one declared in the sources but inactive; throws for a name that no
  // source declares.
  GLint location(const std::string& uniform) const;
  bool declares(const std::string& uniform) const { return declared_.count(uniform) != 0; }

  // Set on the program in use.
  void set(const std::string& u, int v) const { glUniform1i(location(u), v); }
  void set(const std::string& u, float v) const { glUniform1f(location(u), v); }
  void set(const std::string& u, glm::vec2 v) const { glUniform2f(location(u), v.x, v.y); }
  void set(const std::string& u, glm::vec3 v) const { glUniform3f(location(u), v.x, v.y, v.z); }
  void set(const std::string& u, glm::vec4 v) const {
    glUniform4f(location(u), v.x, v.y, v.z, v.w);
  }
  // A vec3 array from its first element on.
  void set(const std::string& u, const glm::vec3* v, int count) const {
    glUniform3fv(location(u), count, &v[0].x);
  }
  void set(const std::string& u, const glm::mat3& m) const;
  void set(const std::string& u, const glm::mat4& m) const;

 private:
  ProgramObject program_;
  std::string name_;
  std::map<std::string, GLint> uniforms_;
  std::set<std::string> declared_;  // every `uniform` declaration of the sources, in any #if branch
};

// A program of embedded shaders/ files with #defines ("NAME" or "NAME VALUE") and files given at
// run time.
Program makeProgram(const std::string& vertex, const std::string& fragment,
                    std::vector<std::string> defines = {},
                    std::map<std::string, std::string> extraFiles = {});

}  // namespace probe::preview::gl
