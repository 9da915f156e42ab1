#include "preview/passes/scene_pass.h"

#include <glm/gtc/matrix_transform.hpp>
#include <string>
#include <vector>

#include "probe/core/error.h"
#include "probe/lighting/dfg.h"

namespace probe::preview {

namespace {

// The DFG table the pbr materials read: 64 x 64 (bilinear between texels of a smooth function:
// under 0.1 % from the 128 x 128 table), 512 points per texel (probe::dfgTable's rule), RG32F.
constexpr int kDfgSize = 64, kDfgSamples = 512;

}  // namespace

ScenePass::ScenePass() : skybox_(gl::makeProgram("fullscreen.vert", "skybox.frag")) {
  // The default material compiles here, so that an error in a shader file surfaces at once; the
  // others compile on first use (each is tens of milliseconds on llvmpipe, and one render uses
  // one material). The GL tests draw every variant.
  meshProgram(RenderSettings{}.material, false);
}

const gl::Program& ScenePass::meshProgram(display::Material m, bool brightOutput) {
  if (m == display::Material::ChromeGrey) m = display::Material::Pbr;  // two Pbr balls
  const int key = 2 * static_cast<int>(m) + (brightOutput ? 1 : 0);
  auto it = meshVariants_.find(key);
  if (it == meshVariants_.end()) {
    std::vector<std::string> defines = {"PROBE_MATERIAL " + std::to_string(static_cast<int>(m))};
    if (m == display::Material::Pbr) defines.push_back("PROBE_PBR");
    if (brightOutput) defines.push_back("PROBE_BRIGHT_OUTPUT");
    it = meshVariants_.emplace(key, gl::makeProgram("mesh.vert", "mesh.frag", defines)).first;
  }
  return it->second;
}

void ScenePass::ensureDfg() {
  if (dfg_) return;
  const Image table = dfgTable(kDfgSize, kDfgSamples);
  std::vector<float> rg(static_cast<std::size_t>(kDfgSize) * kDfgSize * 2);
  for (int y = 0; y < kDfgSize; ++y)
    for (int x = 0; x < kDfgSize; ++x) {
      rg[(static_cast<std::size_t>(y) * kDfgSize + x) * 2] = table.at(x, y, 0);
      rg[(static_cast<std::size_t>(y) * kDfgSize + x) * 2 + 1] = table.at(x, y, 1);
    }
  dfg_ = gl::makeTexture();
  glBindTexture(GL_TEXTURE_2D, dfg_.get());
  // Row 0 of the table (roughness 0.5 / size) is t's first row: t = roughness, s = n.v.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, kDfgSize, kDfgSize, 0, GL_RG, GL_FLOAT, rg.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glBindTexture(GL_TEXTURE_2D, 0);
}

void ScenePass::resize(int w, int h, bool split) {
  const bool hdrNew = hdr_.ensure(w, h, GL_RGBA16F, true, GL_LINEAR);
  if (split) ldr_.ensure(w, h, GL_RGBA8, true, GL_NEAREST);
  if (bright_.ensure(w, h, GL_RGBA16F, false, GL_LINEAR) || hdrNew || !hdrAndBright_) {
    hdrAndBright_ = gl::makeFramebuffer();
    glBindFramebuffer(GL_FRAMEBUFFER, hdrAndBright_.get());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, hdr_.color.get(),
                           0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, bright_.color.get(),
                           0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, hdr_.depth.get(), 0);
    const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, buffers);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw Error("OpenGL: the scene's bright-pass framebuffer is incomplete");
  }
}

void ScenePass::run(const Frame& f, const GpuScene& scene, bool ldrSide, int x0, int x1,
                    bool brightOutput, Times& times) {
  const RenderSettings& s = f.settings;
  const GLuint cube = ldrSide ? scene.ldrCube.get() : scene.hdrCube.get();
  const bool lit = display::usesImageBasedLighting(s.material);
  const bool balls = s.material == display::Material::ChromeGrey;
  if (lit && !scene.lighting[0].specular)
    throw Error("the " + std::string(display::materialName(s.material)) +
                " material needs the probe's prefiltered lighting, and none was given");
  if (lit) ensureDfg();
  if (balls && !ball_.vao) ball_ = uploadMesh(makeSphere(128, 64));
  PassClock clock(f.profiling);
  glBindFramebuffer(GL_FRAMEBUFFER,
                    brightOutput ? hdrAndBright_.get() : (ldrSide ? ldr_ : hdr_).framebuffer.get());
  glViewport(0, 0, f.width, f.height);
  if (brightOutput && (x0 > 0 || x1 < f.width)) {
    // Outside the drawn columns the bright pass is 0 (the chain reads it there).
    const GLfloat zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 1, zero);
  }
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, 0, x1 - x0, f.height);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  // The mesh first, so that the skybox behind it fails the depth test and is never shaded.
  if (s.showMesh && (scene.mesh.indexCount > 0 || balls))
    drawMesh(f, scene, ldrSide, brightOutput, cube);
  times.mesh += clock.lap();
  drawSky(f, brightOutput, cube);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_SCISSOR_TEST);
  times.skybox += clock.lap();
}

void ScenePass::drawMesh(const Frame& f, const GpuScene& scene, bool ldrSide, bool brightOutput,
                         GLuint cube) {
  const RenderSettings& s = f.settings;
  const bool lit = display::usesImageBasedLighting(s.material);
  const bool balls = s.material == display::Material::ChromeGrey;
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  gl::Draw mesh(meshProgram(s.material, brightOutput));
  if (brightOutput) mesh.set("brightThreshold", s.bloomThreshold);
  mesh.texture("environment", cube, GL_TEXTURE_CUBE_MAP);
  mesh.set("viewProjection", s.camera.projection(f.aspect()) * s.camera.view());
  mesh.set("eye", s.camera.eye());
  // Each material's variant uses only its own parameters; the others are inactive there.
  const display::MaterialParams& m = s.materialParams;
  mesh.set("reflectFactor", m.reflectFactor)
      .set("eta", m.eta)
      .set("etaRgb", m.etaRgb)
      .set("fresnelBias", m.fresnelBias)
      .set("fresnelScale", m.fresnelScale)
      .set("fresnelPower", m.fresnelPower);
  if (lit) {
    // The LDR side is lit by the 8-bit photograph's own chain and SH, in the LDR cube's units.
    if (ldrSide && !scene.lighting[1].specular)
      throw Error(
          "the split screen's LDR side needs the 8-bit probe's own lighting (setLighting's ldr)");
    const LightingTextures& l = scene.lighting[ldrSide ? 1 : 0];
    mesh.texture("prefiltered", l.specular.get(), GL_TEXTURE_CUBE_MAP)
        .texture("dfgTable", dfg_.get())
        .set("specularLevels", static_cast<float>(l.levels))
        .set("irradianceSh", l.sh.data(), 9);
  }
  auto place = [&](const display::PbrSurface* surface, glm::vec4 placement) {
    mesh.set("placement", placement);
    mesh.set("materialColor", surface ? surface->baseColor : m.color);
    if (surface)
      mesh.set("roughness", surface->roughness)
          .set("metallic", surface->metallic)
          .set("reflectance", surface->reflectance)
          .set("specularWeight", surface->specular);
  };
  // A closed, consistently wound mesh shows no back faces: culled, not shaded under the front
  // ones (render_bench: the sphere's mesh pass 26 -> 21 ms, the dragon's 70 -> 39 ms at 720p).
  if (balls || scene.mesh.closed) glEnable(GL_CULL_FACE);
  if (balls) {
    const glm::vec3 right = s.camera.right();
    glBindVertexArray(ball_.vao.get());
    for (const display::ReferenceBall& b : display::referenceBalls()) {
      place(&b.surface, glm::vec4(b.offset * right, b.radius));
      glDrawElements(GL_TRIANGLES, ball_.indexCount, GL_UNSIGNED_INT, nullptr);
    }
  } else {
    const display::PbrSurface surface = display::pbrSurface(m);
    place(lit ? &surface : nullptr, glm::vec4(0, 0, 0, 1));
    glBindVertexArray(scene.mesh.vao.get());
    glDrawElements(GL_TRIANGLES, scene.mesh.indexCount, GL_UNSIGNED_INT, nullptr);
  }
  glDisable(GL_CULL_FACE);
}

void ScenePass::drawSky(const Frame& f, bool brightOutput, GLuint cube) {
  const RenderSettings& s = f.settings;
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_FALSE);
  if (brightOutput && !skyboxBright_.get())
    skyboxBright_ = gl::makeProgram("fullscreen.vert", "skybox.frag", {"PROBE_BRIGHT_OUTPUT"});
  gl::Draw sky(brightOutput ? skyboxBright_ : skybox_);
  if (brightOutput) sky.set("brightThreshold", s.bloomThreshold);
  const glm::mat4 rotation = glm::mat4(glm::mat3(s.camera.view()));
  sky.texture("environment", cube, GL_TEXTURE_CUBE_MAP)
      .set("inverseViewProjection", glm::inverse(s.camera.projection(f.aspect()) * rotation))
      .fullscreen(triangle_);
  glDepthMask(GL_TRUE);
}

}  // namespace probe::preview
