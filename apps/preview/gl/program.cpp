#include "preview/gl/program.h"

#include <cstring>
#include <glm/gtc/type_ptr.hpp>
#include <set>
#include <sstream>

#include "preview/gl/shader_sources.h"
#include "preview/gl/uniform_declarations.h"
#include "probe/core/error.h"

namespace probe::preview::gl {

std::optional<std::string> embeddedShader(const std::string& path) {
  for (std::size_t i = 0; i < kEmbeddedShaderCount; ++i)
    if (path == kEmbeddedShaders[i].path) return std::string(kEmbeddedShaders[i].text);
  return std::nullopt;
}

namespace {

constexpr int kMaxIncludeDepth = 16;

std::optional<std::string> findFile(const std::string& path, const ProgramSources& sources) {
  if (auto it = sources.extraFiles.find(path); it != sources.extraFiles.end()) return it->second;
  return sources.resolver ? sources.resolver(path) : embeddedShader(path);
}

// The quoted name of an `#include "name"` line, or nothing. (Parsed by hand: GCC 12 warns
// inside <regex> under the sanitizer build.)
std::optional<std::string> includeTarget(const std::string& line) {
  std::size_t i = line.find_first_not_of(" \t");
  if (i == std::string::npos || line[i] != '#') return std::nullopt;
  i = line.find_first_not_of(" \t", i + 1);
  if (i == std::string::npos || line.compare(i, 7, "include") != 0) return std::nullopt;
  const std::size_t open = line.find('"', i + 7);
  if (open == std::string::npos || line.find_first_not_of(" \t", i + 7) != open)
    return std::nullopt;
  const std::size_t close = line.find('"', open + 1);
  if (close == std::string::npos || close == open + 1) return std::nullopt;
  return line.substr(open + 1, close - open - 1);
}

void expand(const std::string& path, const std::string& text, const ProgramSources& sources,
            std::vector<std::string>& files, std::set<std::string>& included, int depth,
            const std::string& includedFrom, std::string& out) {
  if (depth > kMaxIncludeDepth)
    throw Error(path + ": #include nested deeper than " + std::to_string(kMaxIncludeDepth));
  const int index = static_cast<int>(files.size());
  files.push_back(path);
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (auto target = includeTarget(line)) {
      if (included.insert(*target).second) {
        auto body = findFile(*target, sources);
        if (!body)
          throw Error(path + ":" + std::to_string(number) + ": #include \"" + *target +
                      "\": no such shader file");
        out += "#line 1 " + std::to_string(files.size()) + "\n";
        expand(*target, *body, sources, files, included, depth + 1, path, out);
      }
      out += "#line " + std::to_string(number + 1) + " " + std::to_string(index) + "\n";
      continue;
    }
    const bool isVersion = line.rfind("#version", 0) == 0;
    if (isVersion && depth > 0)
      throw Error(path + ":" + std::to_string(number) + ": #version in a file included from " +
                  includedFrom);
    out += line;
    out += '\n';
    if (isVersion) {
      for (const std::string& d : sources.defines) out += "#define " + d + "\n";
      out += "#line " + std::to_string(number + 1) + " " + std::to_string(index) + "\n";
    }
  }
}

}  // namespace

std::string preprocessShader(const std::string& path, const ProgramSources& sources,
                             std::vector<std::string>& files) {
  auto text = findFile(path, sources);
  if (!text) throw Error(path + ": no such shader file");
  std::string out;
  std::set<std::string> included{path};
  expand(path, *text, sources, files, included, 0, "", out);
  return out;
}

namespace {

// Digits at `i`, advancing past them; -1 when there are none.
long readNumber(const std::string& s, std::size_t& i) {
  const std::size_t start = i;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
  return i == start ? -1 : std::stol(s.substr(start, i - start));
}

}  // namespace

std::string describeShaderLog(const std::string& log, const std::vector<std::string>& files) {
  auto fileName = [&](long index) {
    return index >= 0 && static_cast<std::size_t>(index) < files.size()
               ? files[static_cast<std::size_t>(index)]
               : "source " + std::to_string(index);
  };
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    std::string entry = line;
    std::size_t i = 0;
    const long source = readNumber(line, i);
    if (source >= 0 && i < line.size()) {
      if (line[i] == ':') {
        // Mesa: "0:12(3): error: ..."
        std::size_t j = i + 1;
        const long number = readNumber(line, j);
        long column = -1;
        if (number >= 0 && j < line.size() && line[j] == '(') {
          ++j;
          column = readNumber(line, j);
          if (column >= 0 && line.compare(j, 2, "):") == 0) {
            std::size_t rest = line.find_first_not_of(' ', j + 2);
            entry = fileName(source) + ":" + std::to_string(number) + ":" + std::to_string(column) +
                    ": " + (rest == std::string::npos ? "" : line.substr(rest));
          }
        }
      } else if (line[i] == '(') {
        // NVIDIA: "0(12) : error C1008: ..."
        std::size_t j = i + 1;
        const long number = readNumber(line, j);
        if (number >= 0 && j < line.size() && line[j] == ')') {
          std::size_t colon = line.find(':', j);
          if (colon != std::string::npos) {
            std::size_t rest = line.find_first_not_of(' ', colon + 1);
            entry = fileName(source) + ":" + std::to_string(number) + ": " +
                    (rest == std::string::npos ? "" : line.substr(rest));
          }
        }
      }
    }
    if (!out.empty()) out += "; ";
    out += entry;
  }
  return out;
}

namespace {

// A shader's or program's info log (glGetShaderiv/InfoLog or glGetProgramiv/InfoLog).
std::string infoLog(GLuint object, void (*getiv)(GLuint, GLenum, GLint*),
                    void (*getLog)(GLuint, GLsizei, GLsizei*, GLchar*)) {
  GLint length = 0;
  getiv(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  getLog(object, length, nullptr, log.data());
  log.resize(std::strlen(log.c_str()));
  return log;
}

ShaderObject compile(GLenum stage, const std::string& path, const ProgramSources& sources,
                     std::set<std::string>& declared) {
  std::vector<std::string> files;
  const std::string source = preprocessShader(path, sources, files);
  declared.merge(declaredUniforms(source));
  ShaderObject shader(glCreateShader(stage));
  const char* text = source.c_str();
  glShaderSource(shader.get(), 1, &text, nullptr);
  glCompileShader(shader.get());
  GLint ok = GL_FALSE;
  glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE)
    throw Error("GLSL compile error: " +
                describeShaderLog(infoLog(shader.get(), glGetShaderiv, glGetShaderInfoLog), files));
  return shader;
}

}  // namespace

Program::Program(const ProgramSources& sources) : name_(sources.vertex + "+" + sources.fragment) {
  ShaderObject vs = compile(GL_VERTEX_SHADER, sources.vertex, sources, declared_);
  ShaderObject fs = compile(GL_FRAGMENT_SHADER, sources.fragment, sources, declared_);
  program_ = ProgramObject(glCreateProgram());
  glAttachShader(program_.get(), vs.get());
  glAttachShader(program_.get(), fs.get());
  glLinkProgram(program_.get());
  GLint ok = GL_FALSE;
  glGetProgramiv(program_.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE)
    throw Error(name_ + ": GLSL link error: " +
                singleLine(infoLog(program_.get(), glGetProgramiv, glGetProgramInfoLog)));
  glDetachShader(program_.get(), vs.get());
  glDetachShader(program_.get(), fs.get());

  GLint count = 0, maxLength = 0;
  glGetProgramiv(program_.get(), GL_ACTIVE_UNIFORMS, &count);
  glGetProgramiv(program_.get(), GL_ACTIVE_UNIFORM_MAX_LENGTH, &maxLength);
  std::string buffer(static_cast<std::size_t>(std::max(maxLength, 1)), '\0');
  for (GLint i = 0; i < count; ++i) {
    GLsizei length = 0;
    GLint size = 0;
    GLenum type = 0;
    glGetActiveUniform(program_.get(), static_cast<GLuint>(i), maxLength, &length, &size, &type,
                       buffer.data());
    std::string uniform(buffer.data(), static_cast<std::size_t>(length));
    if (uniform.rfind("gl_", 0) == 0) continue;
    const GLint loc = glGetUniformLocation(program_.get(), uniform.c_str());
    if (loc < 0) continue;  // a uniform block member
    if (uniform.size() > 3 && uniform.compare(uniform.size() - 3, 3, "[0]") == 0)
      uniforms_[uniform.substr(0, uniform.size() - 3)] = loc;
    uniforms_[uniform] = loc;
  }
}

GLint Program::location(const std::string& uniform) const {
  auto it = uniforms_.find(uniform);
  if (it != uniforms_.end()) return it->second;
  if (declared_.count(uniform) != 0) return -1;
  throw Error(name_ + ": no uniform '" + uniform + "' is declared in its sources");
}

Program makeProgram(const std::string& vertex, const std::string& fragment,
                    std::vector<std::string> defines,
                    std::map<std::string, std::string> extraFiles) {
  ProgramSources sources;
  sources.vertex = vertex;
  sources.fragment = fragment;
  sources.defines = std::move(defines);
  sources.extraFiles = std::move(extraFiles);
  return Program(sources);
}

void Program::set(const std::string& u, const glm::mat3& m) const {
  glUniformMatrix3fv(location(u), 1, GL_FALSE, glm::value_ptr(m));
}
void Program::set(const std::string& u, const glm::mat4& m) const {
  glUniformMatrix4fv(location(u), 1, GL_FALSE, glm::value_ptr(m));
}

}  // namespace probe::preview::gl
