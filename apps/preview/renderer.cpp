#include "preview/renderer.h"

#include <algorithm>
#include <cmath>

#include "preview/gl/objects.h"
#include "preview/passes/bloom_pass.h"
#include "preview/passes/composite_pass.h"
#include "preview/passes/dof_pass.h"
#include "preview/passes/downsample.h"
#include "preview/passes/exposure_pass.h"
#include "preview/passes/frame.h"
#include "preview/passes/gpu_scene.h"
#include "preview/passes/lens_pass.h"
#include "preview/passes/scene_pass.h"
#include "probe/core/error.h"
#include "probe/display/depth_of_field.h"
#include "probe/layout/cubemap.h"

namespace probe::preview {

namespace {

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

}  // namespace

// The passes in the order render() runs them (apps/preview/passes/, one file each), and what they
// draw: the probe and the mesh (GpuScene).
struct Renderer::State {
  GpuScene scene;
  Downsample down;  // bloom's 13-tap step, shared by bloom and the flare
  ScenePass scenePass;
  LensPass lens{down};
  BloomPass bloom{down};
  ExposurePass exposure;
  DofPass dof;
  CompositePass composite;
  gl::RenderTarget output;  // renderToImage's

  bool profiling = false;
  PassTimes times;
  // What the last frame used, for the read-backs.
  float lastManualStops = 0;
  bool lastAuto = false;
  float lastNear = 0.05f, lastFar = 100;
};

Renderer::Renderer() : s_(std::make_unique<State>()) {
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
  s_->scene.hdrCube = uploadCubeChain(*mips, GL_RGBA16F, false, 1.0f);
  // The seed demo's LDR probe: clamped to [0, 1] and quantised to 8 bits (GL clamps on upload).
  s_->scene.ldrCube = uploadCubeChain(*mips, GL_RGBA8, true, std::exp2(ldrExposureStops));
  s_->scene.ldrExposureStops = ldrExposureStops;
  s_->scene.faceSize = cube.size;
  gl::checkError("uploading the environment");
}

void Renderer::setMesh(const MeshData& mesh) {
  s_->scene.mesh = uploadMesh(mesh);
  gl::checkError("uploading the mesh");
}

void Renderer::setLighting(const ImageBasedLighting& hdr, const ImageBasedLighting* ldr) {
  auto set = [](LightingTextures& t, const ImageBasedLighting& l) {
    if (l.specular.empty()) throw Error("the prefiltered lighting has no levels");
    t.specular = uploadCubeChain(l.specular, GL_RGBA16F, false, 1.0f);
    t.levels = static_cast<int>(l.specular.size());
    t.sh = l.irradianceSh;
  };
  set(s_->scene.lighting[0], hdr);
  if (ldr)
    set(s_->scene.lighting[1], *ldr);
  else
    s_->scene.lighting[1] = {};
  gl::checkError("uploading the prefiltered lighting");
}

bool Renderer::hasLighting() const { return bool(s_->scene.lighting[0].specular); }

bool Renderer::hasEnvironment() const { return bool(s_->scene.hdrCube); }
int Renderer::environmentFaceSize() const { return s_->scene.faceSize; }

void Renderer::setOcioView(const OcioView& view) { s_->composite.setOcioView(view); }

std::string Renderer::ocioDescription() const { return s_->composite.ocioDescription(); }

void Renderer::render(const RenderSettings& s, int w, int h, double dt, unsigned framebuffer,
                      OutputKind output) {
  if (!s_->scene.hdrCube) throw Error("no environment to render");
  if (w <= 0 || h <= 0) return;
  State& st = *s_;
  Frame f{s, w, h};
  f.splitX =
      s.split
          ? std::clamp(static_cast<int>(std::lround(s.splitPosition * static_cast<float>(w))), 0, w)
          : w;
  const bool hdrSide = f.splitX > 0;
  f.bloom = s.bloom && s.bloomIntensity > 0 && hdrSide;
  f.streaks = s.streaks.intensity > 0 && s.streaks.count > 0 && hdrSide;
  f.flare = s.flare.intensity > 0 && hdrSide;
  f.dof = s.dof.fNumber > 0 && hdrSide;  // on the HDR side's scene; bloom and lens see it sharp
  f.profiling = st.profiling;

  st.scenePass.resize(w, h, s.split);
  st.bloom.resize(w, h);
  st.lens.resize(w, h);
  st.times = {};
  ScenePass::Times scene;
  st.scenePass.run(f, st.scene, false, 0, f.hdrColumns(), f.brightPass(), scene);
  if (s.split && f.splitX < w) st.scenePass.run(f, st.scene, true, f.splitX, w, false, scene);
  st.times.mesh = scene.mesh;
  st.times.skybox = scene.skybox;

  PassClock clock(f.profiling);
  LensPass::Times lens;
  if (f.lens()) st.lens.run(f, st.scenePass.bright(), lens);
  st.times.streaks = lens.streaks;
  st.times.flare = lens.flare;
  clock.lap();
  if (f.bloom) st.bloom.run(f, st.scenePass.bright());
  st.times.bloom = clock.lap();
  if (s.autoExposure) st.exposure.run(f, st.scenePass.hdr(), dt);
  st.times.exposure = clock.lap();
  if (f.dof) st.dof.run(f, st.scenePass.hdr());
  st.times.dof = clock.lap();

  CompositePass::Inputs in;
  in.sceneHdr = st.scenePass.hdr().color.get();
  in.sceneLdr = st.scenePass.ldr().color.get();
  in.bloom = st.bloom.result();
  in.bloomLevels = st.bloom.levelCount();
  in.adaptedExposure = st.exposure.result();
  in.lensImage = st.lens.result();
  in.dofBlurred = st.dof.result();
  in.ldrExposureStops = st.scene.ldrExposureStops;
  st.lastManualStops = st.composite.run(f, in, framebuffer, output);
  st.times.toneMap = clock.lap();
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
  return readTarget(s_->scenePass.hdr().framebuffer.get(), s_->scenePass.hdr().width,
                    s_->scenePass.hdr().height);
}

std::optional<glm::vec3> Renderer::readScenePixel(int x, int y) const {
  const gl::RenderTarget& t = s_->scenePass.hdr();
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
  const gl::RenderTarget& t = s_->scenePass.hdr();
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
  return s_->lastManualStops + (s_->lastAuto ? s_->exposure.readStops() : 0.0f);
}

int Renderer::bloomLevels() const { return s_->bloom.levelCount(); }

void Renderer::setProfiling(bool on) { s_->profiling = on; }
const PassTimes& Renderer::lastPassTimes() const { return s_->times; }

}  // namespace probe::preview
