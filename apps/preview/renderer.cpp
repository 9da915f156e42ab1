#include "preview/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <map>
#include <optional>

#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/ocio_display.h"
#include "probe/core/error.h"
#include "probe/display/bloom.h"
#include "probe/layout/cubemap.h"
#include "probe/lighting/dfg.h"

namespace probe::preview {

namespace {

// The auto-exposure grid: a power of two, so that its mip chain ends in an exact mean.
constexpr int kLuminanceWidth = 256, kLuminanceHeight = 128;

gl::Program makeProgram(const std::string& vertex, const std::string& fragment,
                        std::vector<std::string> defines = {},
                        std::map<std::string, std::string> extra = {}) {
  gl::ProgramSources sources;
  sources.vertex = vertex;
  sources.fragment = fragment;
  sources.defines = std::move(defines);
  sources.extraFiles = std::move(extra);
  return gl::Program(sources);
}

// A face's texels as RGBA float, the layout GL takes (grey and two-channel images widened).
void faceRgba(const Image& face, std::vector<float>& out) {
  const std::size_t n = face.pixelCount();
  out.resize(n * 4);
  const int c = face.channels;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = face.pixels.data() + i * static_cast<std::size_t>(c);
    float* q = out.data() + i * 4;
    q[0] = p[0];
    q[1] = c >= 3 ? p[1] : p[0];
    q[2] = c >= 3 ? p[2] : p[0];
    q[3] = 1.0f;
  }
}

Image readTarget(GLuint framebuffer, int width, int height) {
  std::vector<float> rgba(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, rgba.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl::checkError("reading back a framebuffer");
  Image image(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float* p = rgba.data() + (static_cast<std::size_t>(height - 1 - y) * width + x) * 4;
      float* q = image.pixel(x, y);
      q[0] = p[0];
      q[1] = p[1];
      q[2] = p[2];
    }
  return image;
}

// A cube map texture from a mip chain (level 0 first), each value times `scale` (GL clamps it
// for a fixed-point format); with generateLowerLevels only level 0 is read and GL makes the rest.
gl::Texture uploadCubeChain(const std::vector<Cubemap>& chain, GLenum internalFormat,
                            bool generateLowerLevels, float scale) {
  gl::Texture texture = gl::makeTexture();
  glBindTexture(GL_TEXTURE_CUBE_MAP, texture.get());
  const int count = generateLowerLevels ? 1 : static_cast<int>(chain.size());
  std::vector<float> rgba;
  for (int level = 0; level < count; ++level) {
    const Cubemap& c = chain[static_cast<std::size_t>(level)];
    for (int f = 0; f < 6; ++f) {
      faceRgba(c.faces[static_cast<std::size_t>(f)], rgba);
      if (scale != 1.0f)
        for (float& v : rgba) v *= scale;
      glTexImage2D(static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), level,
                   static_cast<GLint>(internalFormat), c.size, c.size, 0, GL_RGBA, GL_FLOAT,
                   rgba.data());
    }
  }
  if (generateLowerLevels) glGenerateMipmap(GL_TEXTURE_CUBE_MAP);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTexParameteri(GL_TEXTURE_CUBE_MAP, wrap, GL_CLAMP_TO_EDGE);
  if (!generateLowerLevels) glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, count - 1);
  return texture;
}

// Interleaved positions and normals into a vertex array; returns the index count.
GLsizei uploadMesh(const MeshData& mesh, gl::VertexArray& vao, gl::Buffer& vertices,
                   gl::Buffer& indices) {
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    const glm::vec3& n = mesh.normals[i];
    interleaved.insert(interleaved.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
  }
  vao = gl::makeVertexArray();
  vertices = gl::makeBuffer();
  indices = gl::makeBuffer();
  glBindVertexArray(vao.get());
  glBindBuffer(GL_ARRAY_BUFFER, vertices.get());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices.get());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  const GLsizei stride = 6 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  return static_cast<GLsizei>(mesh.indices.size());
}

// The DFG table the pbr materials read: 64 x 64 (bilinear between texels of a smooth function:
// under 0.1 % from the 128 x 128 table), 512 points per texel (probe::dfgTable's rule), RG32F.
constexpr int kDfgSize = 64, kDfgSamples = 512;

class PassClock {
 public:
  explicit PassClock(bool on) : on_(on) {
    if (on_) {
      glFinish();
      start_ = std::chrono::steady_clock::now();
    }
  }
  // Milliseconds since the last lap (0 when profiling is off).
  double lap() {
    if (!on_) return 0;
    glFinish();
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

 private:
  bool on_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

struct Renderer::State {
  gl::Program skybox, skyboxBright, down, up, lensDown, luminance, adapt, streak, flare, dofPrepare,
      dofBlur;
  // Variants by #define, compiled on first use: per material, and per tone map / bloom /
  // output kind (OCIO: per bloom and output).
  std::map<int, gl::Program> meshVariants;
  std::map<std::string, gl::Program> compositeVariants;
  std::string ocioShader;
  std::optional<OcioDisplay> ocio;

  gl::VertexArray emptyVao;
  gl::VertexArray meshVao;
  gl::Buffer meshVertices, meshIndices;
  GLsizei meshIndexCount = 0;
  bool meshClosed = false;  // MeshData::closed: back faces culled

  gl::Texture hdrCube, ldrCube;
  int faceSize = 0;
  struct LightingTextures {
    gl::Texture specular;
    int levels = 0;
    std::array<glm::vec3, 9> sh{};
  };
  LightingTextures lighting[2];  // HDR, LDR side
  gl::Texture dfg;               // made on first use
  gl::VertexArray ballVao;       // the reference balls' sphere, made on first use
  gl::Buffer ballVertices, ballIndices;
  GLsizei ballIndexCount = 0;
  float ldrExposureStops = 0;

  gl::RenderTarget sceneHdr, sceneLdr, brightTarget, output;
  // sceneHdr's colour and depth with brightTarget as a second attachment: the scene passes write
  // bloom's bright pass themselves (lib/bright_output.glsl).
  gl::Framebuffer sceneBrightFramebuffer;
  std::vector<gl::RenderTarget> levels;  // bloom levels 1..N
  // At streakSourceLevel's size: the effects' image of the bright pass, the streak passes'
  // ping-pong pair, and the lens image, where the streaks' last passes and the flare add their
  // light already scaled by their intensities; at flareSourceLevel's, the flare's source when
  // smaller (display/lens.h).
  gl::RenderTarget lensSource, streakPing, streakPong, lensImage, flareSourceTarget;
  // Depth of field at half resolution: the prepared scene (colour, signed radius) and the blurred
  // far and near fields, premultiplied.
  gl::RenderTarget dofPrepared, dofBlurred;
  float lastNear = 0.05f, lastFar = 100;
  gl::Texture luminanceGrid;
  gl::Framebuffer luminanceFramebuffer;
  int luminanceTopLevel = 0;
  gl::RenderTarget adapted[2];
  int adaptedCurrent = 0;
  bool adaptationValid = false;

  bool profiling = false;
  PassTimes times;
  float lastManualStops = 0;
  bool lastAuto = false;

  void ensureTargets(int w, int h, bool split);
  const gl::Program& meshProgram(display::Material m, bool brightOutput = false) {
    if (m == display::Material::ChromeGrey) m = display::Material::Pbr;  // two Pbr balls
    const int key = 2 * static_cast<int>(m) + (brightOutput ? 1 : 0);
    auto it = meshVariants.find(key);
    if (it == meshVariants.end()) {
      std::vector<std::string> defines = {"PROBE_MATERIAL " + std::to_string(static_cast<int>(m))};
      if (m == display::Material::Pbr) defines.push_back("PROBE_PBR");
      if (brightOutput) defines.push_back("PROBE_BRIGHT_OUTPUT");
      it = meshVariants.emplace(key, makeProgram("mesh.vert", "mesh.frag", defines)).first;
    }
    return it->second;
  }
  void ensureDfg() {
    if (dfg) return;
    const Image table = dfgTable(kDfgSize, kDfgSamples);
    std::vector<float> rg(static_cast<std::size_t>(kDfgSize) * kDfgSize * 2);
    for (int y = 0; y < kDfgSize; ++y)
      for (int x = 0; x < kDfgSize; ++x) {
        rg[(static_cast<std::size_t>(y) * kDfgSize + x) * 2] = table.at(x, y, 0);
        rg[(static_cast<std::size_t>(y) * kDfgSize + x) * 2 + 1] = table.at(x, y, 1);
      }
    dfg = gl::makeTexture();
    glBindTexture(GL_TEXTURE_2D, dfg.get());
    // Row 0 of the table (roughness 0.5 / size) is t's first row: t = roughness, s = n.v.
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, kDfgSize, kDfgSize, 0, GL_RG, GL_FLOAT, rg.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindTexture(GL_TEXTURE_2D, 0);
  }
  // ldrSide: the split screen's LDR side, which takes none of the HDR side's effects.
  const gl::Program& compositeProgram(display::ToneMap op, bool bloomOn, bool linear, bool useOcio,
                                      bool lensOn = false, bool dofOn = false,
                                      bool ldrSide = false) {
    if (ldrSide) bloomOn = lensOn = dofOn = false;
    const std::string key = std::to_string(static_cast<int>(op)) + (bloomOn ? "b" : "-") +
                            (lensOn ? "s" : "-") + (dofOn ? "f" : "-") + (ldrSide ? "L" : "-") +
                            (linear ? "l" : "d") + (useOcio ? "o" : "-");
    auto it = compositeVariants.find(key);
    if (it == compositeVariants.end()) {
      std::vector<std::string> defines = {
          "PROBE_BLOOM " + std::string(bloomOn ? "1" : "0"),
          "PROBE_LENS " + std::string(lensOn ? "1" : "0"),
          "PROBE_DOF " + std::string(dofOn ? "1" : "0"),
          "PROBE_SIDE " + std::string(ldrSide ? "1" : "0"),
          "PROBE_LINEAR_OUTPUT " + std::string(linear ? "true" : "false")};
      if (useOcio)
        defines.push_back("PROBE_OCIO");
      else
        defines.push_back("PROBE_TONEMAP " + std::to_string(static_cast<int>(op)));
      it = compositeVariants
               .emplace(
                   key,
                   makeProgram("fullscreen.vert", "composite.frag", defines,
                               {{"ocio.glsl", useOcio ? ocioShader : "// no OpenColorIO view\n"}}))
               .first;
    }
    return it->second;
  }
  void drawFullscreen() const {
    glBindVertexArray(emptyVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  // brightOutput: the HDR side, writing bloom's bright pass into brightTarget too.
  void drawScene(const RenderSettings& s, int w, int h, bool ldrSide,
                 const gl::RenderTarget& target, int x0, int x1, bool brightOutput, double& meshMs,
                 double& skyMs);
  void renderBloom(const RenderSettings& s, int w, int h, int hdrWidth, bool bloomOn,
                   bool streaksOn, bool flareOn);
  // One 13-tap step down (bloom_down.frag) from `from` into `to`; with split set, over to's
  // first `columns` columns only, the rest cleared to 0.
  void drawDownsample(const gl::RenderTarget& from, const gl::RenderTarget& to, bool split,
                      int columns);
  void renderStreaks(const RenderSettings& s);
  void renderDof(const RenderSettings& s, int w, int h, float focus, float cocScale);
  void renderFlare(const RenderSettings& s, int w, int h);
  void renderExposure(const RenderSettings& s, int hdrWidth, int w, double dt);
};

void Renderer::State::ensureTargets(int w, int h, bool split) {
  const bool sceneNew = sceneHdr.ensure(w, h, GL_RGBA16F, true, GL_LINEAR);
  if (split) sceneLdr.ensure(w, h, GL_RGBA8, true, GL_NEAREST);
  if (brightTarget.ensure(w, h, GL_RGBA16F, false, GL_LINEAR) || sceneNew ||
      !sceneBrightFramebuffer) {
    sceneBrightFramebuffer = gl::makeFramebuffer();
    glBindFramebuffer(GL_FRAMEBUFFER, sceneBrightFramebuffer.get());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                           sceneHdr.color.get(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D,
                           brightTarget.color.get(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, sceneHdr.depth.get(),
                           0);
    const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, buffers);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw Error("OpenGL: the scene's bright-pass framebuffer is incomplete");
  }
  const auto sizes = display::bloomLevelSizes(w, h);
  levels.resize(sizes.size());
  for (std::size_t i = 0; i < sizes.size(); ++i)
    levels[i].ensure(sizes[i][0], sizes[i][1], GL_RGBA16F, false, GL_LINEAR);
  const auto& lens =
      sizes[static_cast<std::size_t>(display::streakSourceLevel(static_cast<int>(sizes.size())))];
  for (gl::RenderTarget* t : {&lensSource, &streakPing, &streakPong, &lensImage})
    t->ensure(lens[0], lens[1], GL_RGBA16F, false, GL_LINEAR);
  const auto& flareSize =
      sizes[static_cast<std::size_t>(display::flareSourceLevel(static_cast<int>(sizes.size())))];
  flareSourceTarget.ensure(flareSize[0], flareSize[1], GL_RGBA16F, false, GL_LINEAR);
  if (!luminanceGrid) {
    luminanceGrid = gl::makeTexture();
    glBindTexture(GL_TEXTURE_2D, luminanceGrid.get());
    int levelsCount = 0;
    for (int lw = kLuminanceWidth, lh = kLuminanceHeight;;
         lw = std::max(1, lw / 2), lh = std::max(1, lh / 2)) {
      glTexImage2D(GL_TEXTURE_2D, levelsCount, GL_R32F, lw, lh, 0, GL_RED, GL_FLOAT, nullptr);
      if (lw == 1 && lh == 1) break;
      ++levelsCount;
    }
    luminanceTopLevel = levelsCount;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levelsCount);
    luminanceFramebuffer = gl::makeFramebuffer();
    glBindFramebuffer(GL_FRAMEBUFFER, luminanceFramebuffer.get());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, luminanceGrid.get(),
                           0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    for (gl::RenderTarget& a : adapted) a.ensure(1, 1, GL_R32F, false, GL_NEAREST);
  }
}

void Renderer::State::drawScene(const RenderSettings& s, int w, int h, bool ldrSide,
                                const gl::RenderTarget& target, int x0, int x1, bool brightOutput,
                                double& meshMs, double& skyMs) {
  const GLuint cube = ldrSide ? ldrCube.get() : hdrCube.get();
  const bool lit = display::usesImageBasedLighting(s.material);
  const bool balls = s.material == display::Material::ChromeGrey;
  if (lit && !lighting[0].specular)
    throw Error("the " + std::string(display::materialName(s.material)) +
                " material needs the probe's prefiltered lighting, and none was given");
  if (lit) ensureDfg();
  if (balls && !ballVao)
    ballIndexCount = uploadMesh(makeSphere(128, 64), ballVao, ballVertices, ballIndices);
  PassClock clock(profiling);
  glBindFramebuffer(GL_FRAMEBUFFER,
                    brightOutput ? sceneBrightFramebuffer.get() : target.framebuffer.get());
  glViewport(0, 0, w, h);
  if (brightOutput && (x0 > 0 || x1 < w)) {
    // Outside the drawn columns the bright pass is 0 (the chain reads it there).
    const GLfloat zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 1, zero);
  }
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, 0, x1 - x0, h);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_CUBE_MAP, cube);

  const float aspect = static_cast<float>(w) / static_cast<float>(h);
  const glm::mat4 projection = s.camera.projection(aspect);
  const glm::mat4 view = s.camera.view();
  // The mesh first, so that the skybox behind it fails the depth test and is never shaded.
  if (s.showMesh && (meshIndexCount > 0 || balls)) {
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    const gl::Program& mesh = meshProgram(s.material, brightOutput);
    mesh.use();
    if (brightOutput) mesh.set("brightThreshold", s.bloomThreshold);
    mesh.set("environment", 0);
    mesh.set("viewProjection", projection * view);
    mesh.set("eye", s.camera.eye());
    const display::MaterialParams& m = s.materialParams;
    // Each material's variant uses only its own parameters.
    mesh.setIfPresent("reflectFactor", m.reflectFactor);
    mesh.setIfPresent("eta", m.eta);
    mesh.setIfPresent("etaRgb", m.etaRgb);
    mesh.setIfPresent("fresnelBias", m.fresnelBias);
    mesh.setIfPresent("fresnelScale", m.fresnelScale);
    mesh.setIfPresent("fresnelPower", m.fresnelPower);
    if (lit) {
      // The LDR side is lit by the 8-bit photograph's own chain and SH, in the LDR cube's units.
      if (ldrSide && !lighting[1].specular)
        throw Error(
            "the split screen's LDR side needs the 8-bit probe's own lighting (setLighting's ldr)");
      const LightingTextures& l = ldrSide ? lighting[1] : lighting[0];
      const std::array<glm::vec3, 9>& sh = l.sh;
      glActiveTexture(GL_TEXTURE1);
      glBindTexture(GL_TEXTURE_CUBE_MAP, l.specular.get());
      glActiveTexture(GL_TEXTURE2);
      glBindTexture(GL_TEXTURE_2D, dfg.get());
      glActiveTexture(GL_TEXTURE0);
      mesh.set("prefiltered", 1);
      mesh.set("dfgTable", 2);
      mesh.set("specularLevels", static_cast<float>(l.levels));
      mesh.set("irradianceSh", sh.data(), 9);
    }
    auto draw = [&](const display::PbrSurface* surface, glm::vec4 placement) {
      mesh.set("placement", placement);
      mesh.set("materialColor", surface ? surface->baseColor : m.color);
      if (surface) {
        mesh.set("roughness", surface->roughness);
        mesh.set("metallic", surface->metallic);
        mesh.set("reflectance", surface->reflectance);
        mesh.set("specularWeight", surface->specular);
      }
    };
    // A closed, consistently wound mesh shows no back faces: culled, not shaded under the front
    // ones (render_bench: the sphere's mesh pass 26 -> 21 ms, the dragon's 70 -> 39 ms at 720p).
    if (balls || meshClosed) glEnable(GL_CULL_FACE);
    if (balls) {
      const glm::vec3 right = s.camera.right();
      glBindVertexArray(ballVao.get());
      for (const display::ReferenceBall& b : display::referenceBalls()) {
        draw(&b.surface, glm::vec4(b.offset * right, b.radius));
        glDrawElements(GL_TRIANGLES, ballIndexCount, GL_UNSIGNED_INT, nullptr);
      }
    } else {
      const display::PbrSurface surface = display::pbrSurface(m);
      draw(lit ? &surface : nullptr, glm::vec4(0, 0, 0, 1));
      glBindVertexArray(meshVao.get());
      glDrawElements(GL_TRIANGLES, meshIndexCount, GL_UNSIGNED_INT, nullptr);
    }
    glDisable(GL_CULL_FACE);
  }
  meshMs += clock.lap();
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_FALSE);
  if (brightOutput && skyboxBright.get() == 0)
    skyboxBright = makeProgram("fullscreen.vert", "skybox.frag", {"PROBE_BRIGHT_OUTPUT"});
  const gl::Program& sky = brightOutput ? skyboxBright : skybox;
  sky.use();
  if (brightOutput) sky.set("brightThreshold", s.bloomThreshold);
  sky.set("environment", 0);
  sky.set("inverseViewProjection", glm::inverse(projection * glm::mat4(glm::mat3(view))));
  drawFullscreen();
  glDepthMask(GL_TRUE);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_SCISSOR_TEST);
  skyMs += clock.lap();
}

void Renderer::State::renderDof(const RenderSettings& s, int w, int h, float focus,
                                float cocScale) {
  const int hw = (w + 1) / 2, hh = (h + 1) / 2;
  dofPrepared.ensure(hw, hh, GL_RGBA16F, false, GL_LINEAR);
  dofBlurred.ensure(hw, hh, GL_RGBA16F, false, GL_LINEAR);
  const float maxRadius = 0.5f * display::kDofMaxRadiusPixels;  // half-resolution pixels
  glBindFramebuffer(GL_FRAMEBUFFER, dofPrepared.framebuffer.get());
  glViewport(0, 0, hw, hh);
  dofPrepare.use();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, sceneHdr.color.get());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, sceneHdr.depth.get());
  dofPrepare.set("scene", 0);
  dofPrepare.set("depth", 1);
  dofPrepare.set("nearPlane", s.camera.nearPlane);
  dofPrepare.set("farPlane", s.camera.farPlane);
  dofPrepare.set("focus", focus);
  dofPrepare.set("cocScale", cocScale);
  dofPrepare.set("maxRadius", maxRadius);
  drawFullscreen();
  glBindFramebuffer(GL_FRAMEBUFFER, dofBlurred.framebuffer.get());
  dofBlur.use();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, dofPrepared.color.get());
  dofBlur.set("prepared", 0);
  dofBlur.set("reach", std::min(maxRadius, display::kDofNearReachPixels));
  dofBlur.set("maxRadius", maxRadius);
  static const std::vector<glm::vec3> taps = display::dofTaps();
  glUniform3fv(glGetUniformLocation(dofBlur.get(), "taps"), static_cast<GLsizei>(taps.size()),
               &taps[0].x);
  drawFullscreen();
}

void Renderer::State::renderStreaks(const RenderSettings& s) {
  // Per direction kStreakPasses passes, ping-ponging; the last one adds into the lens image.
  const gl::RenderTarget& source = lensSource;
  glViewport(0, 0, lensImage.width, lensImage.height);
  streak.use();
  streak.set("source", 0);
  streak.set("sourceTexel", glm::vec2(1.0f / static_cast<float>(source.width),
                                      1.0f / static_cast<float>(source.height)));
  glActiveTexture(GL_TEXTURE0);
  const int count = std::max(1, s.streaks.count);
  for (int k = 0; k < count; ++k) {
    streak.set("direction", display::streakDirection(s.streaks, k));
    const gl::RenderTarget* from = &source;
    for (int n = 0; n < display::kStreakPasses; ++n) {
      const bool last = n == display::kStreakPasses - 1;
      const gl::RenderTarget& to = last ? lensImage : (n % 2 == 0 ? streakPing : streakPong);
      glBindFramebuffer(GL_FRAMEBUFFER, to.framebuffer.get());
      glBindTexture(GL_TEXTURE_2D, from->color.get());
      const float step = std::pow(static_cast<float>(display::kStreakTaps), static_cast<float>(n));
      const auto w4 = display::streakWeights(s.streaks.attenuation, n);
      streak.set("step", step);
      streak.set("weights", glm::vec4(w4[0], w4[1], w4[2], w4[3]));
      streak.set("weight", last ? s.streaks.intensity / static_cast<float>(count) : 1.0f);
      if (last) {
        glEnable(GL_BLEND);
        glBlendFunc(GL_ONE, GL_ONE);
      }
      drawFullscreen();
      if (last) glDisable(GL_BLEND);
      from = &to;
    }
  }
}

void Renderer::State::drawDownsample(const gl::RenderTarget& from, const gl::RenderTarget& to,
                                     bool split, int columns) {
  glBindFramebuffer(GL_FRAMEBUFFER, to.framebuffer.get());
  glViewport(0, 0, to.width, to.height);
  if (split) {
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glScissor(0, 0, columns, to.height);
    glEnable(GL_SCISSOR_TEST);
  }
  down.use();
  down.set("source", 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, from.color.get());
  down.set("sourceTexel", glm::vec2(1.0f / static_cast<float>(from.width),
                                    1.0f / static_cast<float>(from.height)));
  drawFullscreen();
  glDisable(GL_SCISSOR_TEST);
}

void Renderer::State::renderFlare(const RenderSettings& s, int w, int h) {
  const int count = static_cast<int>(levels.size());
  const bool own = display::flareSourceLevel(count) > display::streakSourceLevel(count);
  if (own) drawDownsample(lensSource, flareSourceTarget, false, 0);  // bloom's 13-tap step
  const gl::RenderTarget& source = own ? flareSourceTarget : lensSource;
  glBindFramebuffer(GL_FRAMEBUFFER, lensImage.framebuffer.get());
  glViewport(0, 0, lensImage.width, lensImage.height);
  flare.use();
  flare.set("weight", s.flare.intensity);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, source.color.get());
  flare.set("source", 0);
  flare.set("sourceTexel", glm::vec2(1.0f / static_cast<float>(source.width),
                                     1.0f / static_cast<float>(source.height)));
  flare.set("ghosts", std::clamp(s.flare.ghosts, 0, 16));
  flare.set("dispersal", s.flare.dispersal);
  flare.set("haloWidth", s.flare.haloWidth);
  flare.set("chromatic", s.flare.chromatic);
  flare.set("aspect", static_cast<float>(w) / static_cast<float>(h));
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  drawFullscreen();
  glDisable(GL_BLEND);
}

void Renderer::State::renderBloom(const RenderSettings& s, int w, int h, int hdrWidth, bool bloomOn,
                                  bool streaksOn, bool flareOn) {
  // The bright pass is in brightTarget already, written by the HDR side's scene passes (0 right
  // of a split divider).
  glClearColor(0, 0, 0, 0);
  glActiveTexture(GL_TEXTURE0);
  // Streaks and flare read their own quarter-resolution image of the bright pass (display/lens.h)
  // and add into one lens image, which the composite reads with one tap.
  PassClock clock(profiling);
  if (streaksOn || flareOn) {
    glBindFramebuffer(GL_FRAMEBUFFER, lensSource.framebuffer.get());
    glViewport(0, 0, lensSource.width, lensSource.height);
    lensDown.use();
    lensDown.set("source", 0);
    glBindTexture(GL_TEXTURE_2D, brightTarget.color.get());
    lensDown.set("sourceTexel",
                 glm::vec2(1.0f / static_cast<float>(w), 1.0f / static_cast<float>(h)));
    lensDown.set("scale", glm::vec2(static_cast<float>(w) / static_cast<float>(lensSource.width),
                                    static_cast<float>(h) / static_cast<float>(lensSource.height)));
    drawFullscreen();
    glBindFramebuffer(GL_FRAMEBUFFER, lensImage.framebuffer.get());
    glClear(GL_COLOR_BUFFER_BIT);
  }
  const double sourceMs = clock.lap();  // the streaks' when on, else the flare's
  if (streaksOn) renderStreaks(s);
  times.streaks = clock.lap() + (streaksOn ? sourceMs : 0.0);
  if (flareOn) renderFlare(s, w, h);
  times.flare = clock.lap() + (streaksOn ? 0.0 : sourceMs);
  if (!bloomOn) return;

  // Under a split screen each level is drawn over the columns that reach the HDR side only, the
  // rest cleared to the 0 the chain would compute there (display::bloomSplitColumns).
  const bool split = hdrWidth < w;
  auto limitColumns = [&](const gl::RenderTarget& level) {
    if (!split) return;
    glScissor(0, 0, display::bloomSplitColumns(w, hdrWidth, level.width), level.height);
    glEnable(GL_SCISSOR_TEST);
  };
  const gl::RenderTarget* source = &brightTarget;
  for (gl::RenderTarget& level : levels) {
    drawDownsample(*source, level, split, display::bloomSplitColumns(w, hdrWidth, level.width));
    source = &level;
  }
  // Up the chain: each level adds the tent-filtered level below it (U_i = L_i + tent(U_i+1)).
  up.use();
  up.set("coarse", 0);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  for (int i = static_cast<int>(levels.size()) - 2; i >= 0; --i) {
    gl::RenderTarget& fine = levels[static_cast<std::size_t>(i)];
    glBindFramebuffer(GL_FRAMEBUFFER, fine.framebuffer.get());
    glViewport(0, 0, fine.width, fine.height);
    limitColumns(fine);
    glBindTexture(GL_TEXTURE_2D, levels[static_cast<std::size_t>(i) + 1].color.get());
    up.set("radius", glm::vec2(1.0f / static_cast<float>(fine.width),
                               1.0f / static_cast<float>(fine.height)));
    drawFullscreen();
    glDisable(GL_SCISSOR_TEST);
  }
  glDisable(GL_BLEND);
}

void Renderer::State::renderExposure(const RenderSettings& s, int hdrWidth, int w, double dt) {
  glBindFramebuffer(GL_FRAMEBUFFER, luminanceFramebuffer.get());
  glViewport(0, 0, kLuminanceWidth, kLuminanceHeight);
  luminance.use();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, sceneHdr.color.get());
  luminance.set("scene", 0);
  // The grid spans the HDR part of the screen only.
  const float fraction = static_cast<float>(hdrWidth) / static_cast<float>(w);
  luminance.set("cell", glm::vec2(fraction / kLuminanceWidth, 1.0f / kLuminanceHeight));
  luminance.set("uvScale", glm::vec2(fraction, 1.0f));
  drawFullscreen();
  glBindTexture(GL_TEXTURE_2D, luminanceGrid.get());
  glGenerateMipmap(GL_TEXTURE_2D);

  const int next = 1 - adaptedCurrent;
  glBindFramebuffer(GL_FRAMEBUFFER, adapted[next].framebuffer.get());
  glViewport(0, 0, 1, 1);
  adapt.use();
  adapt.set("logLuminance", 0);
  adapt.set("topLevel", static_cast<float>(luminanceTopLevel));
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, adapted[adaptedCurrent].color.get());
  adapt.set("previous", 1);
  adapt.set("dt", (dt < 0 || !adaptationValid) ? -1.0f : static_cast<float>(dt));
  adapt.set("tau", s.adaptation.tauSeconds);
  adapt.set("key", s.adaptation.key);
  adapt.set("minStops", s.adaptation.minStops);
  adapt.set("maxStops", s.adaptation.maxStops);
  drawFullscreen();
  glActiveTexture(GL_TEXTURE0);
  adaptedCurrent = next;
  adaptationValid = true;
}

Renderer::Renderer() : s_(std::make_unique<State>()) {
  s_->skybox = makeProgram("fullscreen.vert", "skybox.frag");
  // The default variants compile here, so that an error in a shader file surfaces at once; the
  // others compile on first use (each is tens of milliseconds on llvmpipe, and one render uses
  // one material). The GL tests draw every variant.
  s_->meshProgram(RenderSettings{}.material);
  s_->down = makeProgram("fullscreen.vert", "bloom_down.frag");
  s_->up = makeProgram("fullscreen.vert", "bloom_up.frag");
  s_->streak = makeProgram("fullscreen.vert", "streak.frag");
  s_->flare = makeProgram("fullscreen.vert", "flare.frag");
  s_->lensDown = makeProgram("fullscreen.vert", "lens_down.frag");
  s_->dofPrepare = makeProgram("fullscreen.vert", "dof_prepare.frag");
  s_->dofBlur = makeProgram("fullscreen.vert", "dof_blur.frag");
  s_->luminance = makeProgram("fullscreen.vert", "luminance.frag");
  s_->adapt = makeProgram("fullscreen.vert", "adapt.frag");
  s_->compositeProgram(RenderSettings{}.toneMap, true, false, false);
  s_->emptyVao = gl::makeVertexArray();
  glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
  gl::checkError("creating the renderer");
}

Renderer::~Renderer() = default;

void Renderer::setEnvironment(const Cubemap& cube, const std::vector<Cubemap>& mipsGiven,
                              float ldrExposureStops) {
  if (cube.size <= 0) throw Error("the environment cube map is empty");
  std::vector<Cubemap> computed;
  const std::vector<Cubemap>* mips = &mipsGiven;
  if (mipsGiven.empty()) {
    computed = cubemapMipChain(cube);
    mips = &computed;
  }
  if (mips->empty() || (*mips)[0].size != cube.size)
    throw Error("the environment's mip chain does not start at its face size");
  s_->hdrCube = uploadCubeChain(*mips, GL_RGBA16F, false, 1.0f);
  // The seed demo's LDR probe: clamped to [0, 1] and quantised to 8 bits (GL clamps on upload).
  s_->ldrCube = uploadCubeChain(*mips, GL_RGBA8, true, std::exp2(ldrExposureStops));
  s_->ldrExposureStops = ldrExposureStops;
  s_->faceSize = cube.size;
  gl::checkError("uploading the environment");
}

void Renderer::setMesh(const MeshData& mesh) {
  s_->meshIndexCount = uploadMesh(mesh, s_->meshVao, s_->meshVertices, s_->meshIndices);
  s_->meshClosed = mesh.closed;
  gl::checkError("uploading the mesh");
}

void Renderer::setLighting(const ImageBasedLighting& hdr, const ImageBasedLighting* ldr) {
  auto set = [](State::LightingTextures& t, const ImageBasedLighting& l) {
    if (l.specular.empty()) throw Error("the prefiltered lighting has no levels");
    t.specular = uploadCubeChain(l.specular, GL_RGBA16F, false, 1.0f);
    t.levels = static_cast<int>(l.specular.size());
    t.sh = l.irradianceSh;
  };
  set(s_->lighting[0], hdr);
  if (ldr)
    set(s_->lighting[1], *ldr);
  else
    s_->lighting[1] = {};
  gl::checkError("uploading the prefiltered lighting");
}

bool Renderer::hasLighting() const { return bool(s_->lighting[0].specular); }

bool Renderer::hasEnvironment() const { return bool(s_->hdrCube); }
int Renderer::environmentFaceSize() const { return s_->faceSize; }

void Renderer::setOcioView(const OcioView& view) {
  OcioDisplay ocio(view);
  // Drop the variants of an earlier view, then compile this one now so that errors show here.
  for (auto it = s_->compositeVariants.begin(); it != s_->compositeVariants.end();)
    it = it->first.back() == 'o' ? s_->compositeVariants.erase(it) : std::next(it);
  s_->ocioShader = ocio.shaderText();
  s_->ocio = std::move(ocio);
  s_->compositeProgram(display::ToneMap::Aces, true, false, true);
}

std::string Renderer::ocioDescription() const {
  return s_->ocio ? s_->ocio->description() : std::string();
}

void Renderer::render(const RenderSettings& s, int w, int h, double dt, unsigned framebuffer,
                      OutputKind output) {
  if (!s_->hdrCube) throw Error("no environment to render");
  if (w <= 0 || h <= 0) return;
  State& st = *s_;
  st.times = {};
  st.ensureTargets(w, h, s.split);
  const int splitX =
      s.split
          ? std::clamp(static_cast<int>(std::lround(s.splitPosition * static_cast<float>(w))), 0, w)
          : w;

  const bool bloom = s.bloom && s.bloomIntensity > 0 && splitX > 0;
  const bool streaks = s.streaks.intensity > 0 && s.streaks.count > 0 && splitX > 0;
  const bool flare = s.flare.intensity > 0 && splitX > 0;
  const bool brightPass = bloom || streaks || flare;
  st.drawScene(s, w, h, false, st.sceneHdr, 0, std::max(splitX, 1), brightPass, st.times.mesh,
               st.times.skybox);
  if (s.split && splitX < w)
    st.drawScene(s, w, h, true, st.sceneLdr, splitX, w, false, st.times.mesh, st.times.skybox);

  PassClock clock(st.profiling);
  if (brightPass) st.renderBloom(s, w, h, splitX, bloom, streaks, flare);
  st.times.bloom = clock.lap() - st.times.streaks - st.times.flare;
  if (s.autoExposure) st.renderExposure(s, std::max(splitX, 1), w, dt);
  st.times.exposure = clock.lap();
  // Depth of field on the HDR side's scene (bloom, streaks and flare come from the sharp scene).
  const bool dof = s.dof.fNumber > 0 && splitX > 0;
  if (dof) {
    const float focus = display::focusDistance(s.dof, s.camera.distance, s.camera.fovYDegrees);
    const float cocScale = display::circleOfConfusion(
        s.dof, focus, std::numeric_limits<float>::infinity(), s.camera.fovYDegrees, h);
    st.renderDof(s, w, h, focus, cocScale);
  }
  st.times.dof = clock.lap();

  const bool ocio = s.useOcio && st.ocio && output == OutputKind::Display;
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, w, h);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, st.sceneHdr.color.get());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, s.split ? st.sceneLdr.color.get() : st.sceneHdr.color.get());
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, st.levels.empty() ? 0 : st.levels[0].color.get());
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_2D, st.adapted[st.adaptedCurrent].color.get());
  glActiveTexture(GL_TEXTURE4);
  glBindTexture(GL_TEXTURE_2D, st.lensImage.color.get());
  if (dof) {
    glActiveTexture(GL_TEXTURE5);
    glBindTexture(GL_TEXTURE_2D, st.dofBlurred.color.get());
  }
  const float manual =
      s.toneMapParams.exposureStops + (s.autoExposure ? 0.0f : s.baseExposureStops);
  // Each side of a split is its own variant under a scissor: a software rasteriser runs both
  // sides of a branch, so one program would pay the HDR side's taps on the LDR side and back.
  auto composite = [&](bool ldrSide, int x0, int x1) {
    if (x1 <= x0) return;
    const gl::Program& p = st.compositeProgram(s.toneMap, bloom, output == OutputKind::Linear, ocio,
                                               streaks || flare, dof, ldrSide);
    p.use();
    p.setIfPresent("lensImage", 4);
    p.setIfPresent("dofBlurred", 5);
    p.setIfPresent("sceneHdr", 0);
    p.setIfPresent("sceneLdr", 1);
    p.setIfPresent("bloomLevel1", 2);
    p.setIfPresent("adaptedExposure", 3);
    p.setIfPresent("bloomWeight",
                   bloom ? s.bloomIntensity / static_cast<float>(st.levels.size()) : 0.0f);
    p.setIfPresent("autoExposure", s.autoExposure ? 1 : 0);
    p.setIfPresent("exposureStops", manual);
    p.setIfPresent("ldrScale", std::exp2(-st.ldrExposureStops));
    p.setIfPresent("toneMap", static_cast<int>(s.toneMap));
    p.setIfPresent("maxBrightness", s.toneMapParams.maxBrightness);
    p.setIfPresent("whitePoint", s.toneMapParams.whitePoint);
    p.setIfPresent("splitX", s.split ? static_cast<float>(splitX) : -1.0f);
    p.setIfPresent("linearOutput", output == OutputKind::Linear ? 1 : 0);
    if (ocio) st.ocio->bind(p, 6);
    const bool part = x0 > 0 || x1 < w;
    if (part) {
      glEnable(GL_SCISSOR_TEST);
      glScissor(x0, 0, x1 - x0, h);
    }
    st.drawFullscreen();
    if (part) glDisable(GL_SCISSOR_TEST);
  };
  composite(false, 0, s.split ? splitX : w);
  if (s.split) composite(true, splitX, w);
  glActiveTexture(GL_TEXTURE0);
  st.times.toneMap = clock.lap();
  st.lastManualStops = manual;
  st.lastNear = s.camera.nearPlane;
  st.lastFar = s.camera.farPlane;
  st.lastAuto = s.autoExposure;
  gl::checkError("rendering a frame");
}

Image Renderer::renderToImage(const RenderSettings& s, int w, int h, OutputKind output, double dt) {
  s_->output.ensure(w, h, output == OutputKind::Linear ? GL_RGBA32F : GL_RGBA8, false, GL_NEAREST);
  render(s, w, h, dt, s_->output.framebuffer.get(), output);
  return readTarget(s_->output.framebuffer.get(), w, h);
}

Image Renderer::readSceneBuffer() const {
  return readTarget(s_->sceneHdr.framebuffer.get(), s_->sceneHdr.width, s_->sceneHdr.height);
}

std::optional<glm::vec3> Renderer::readScenePixel(int x, int y) const {
  const gl::RenderTarget& t = s_->sceneHdr;
  if (!t.framebuffer.get() || x < 0 || y < 0 || x >= t.width || y >= t.height) return std::nullopt;
  float rgba[4] = {0, 0, 0, 0};
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.framebuffer.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x, t.height - 1 - y, 1, 1, GL_RGBA, GL_FLOAT, rgba);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl::checkError("reading the value under the cursor");
  return glm::vec3(rgba[0], rgba[1], rgba[2]);
}

std::optional<float> Renderer::readSceneDistance(int x, int y) const {
  const gl::RenderTarget& t = s_->sceneHdr;
  if (!t.framebuffer.get() || x < 0 || y < 0 || x >= t.width || y >= t.height) return std::nullopt;
  float depth = 1;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.framebuffer.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x, t.height - 1 - y, 1, 1, GL_DEPTH_COMPONENT, GL_FLOAT, &depth);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl::checkError("reading the depth under the cursor");
  if (!(depth < 1.0f)) return std::nullopt;  // the sky
  return display::viewDistance(depth, s_->lastNear, s_->lastFar);
}

float Renderer::lastExposureStops() const {
  float stops = s_->lastManualStops;
  if (s_->lastAuto) {
    float value = 0;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, s_->adapted[s_->adaptedCurrent].framebuffer.get());
    glReadPixels(0, 0, 1, 1, GL_RED, GL_FLOAT, &value);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    stops += value;
  }
  return stops;
}

int Renderer::bloomLevels() const { return static_cast<int>(s_->levels.size()); }

void Renderer::setProfiling(bool on) { s_->profiling = on; }
const PassTimes& Renderer::lastPassTimes() const { return s_->times; }

}  // namespace probe::preview
