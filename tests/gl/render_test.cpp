// The renderer against its CPU twins, pixel by pixel, on a headless context: skybox, materials,
// bloom, tone maps, exposure, the split screen and auto-exposure.
#include <OpenColorIO/OpenColorIO.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <glm/glm.hpp>
#include <limits>

#include "gl_fixture.h"
#include "preview/mesh.h"
#include "probe/core/error.h"
#include "probe/display/bloom.h"
#include "probe/display/depth_of_field.h"
#include "probe/display/eye_adaptation.h"
#include "probe/display/lens.h"
#include "probe/display/materials.h"
#include "probe/display/tonemap.h"
#include "probe/lighting/dfg.h"
#include "support/analytic_env.h"

namespace probe::test {
namespace {

using preview::OutputKind;
using preview::RenderSettings;

using Environment = std::function<glm::vec3(glm::vec3)>;

// A cube map point-sampled at texel centres from a function of direction.
Cubemap makeCube(int n, const Environment& env) {
  Cubemap cube(n, 3);
  for (CubeFace f : kCubeFaces)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d = cubeDirection(f, (x + 0.5) / n, (y + 0.5) / n);
        const glm::vec3 v = env(glm::vec3(d.x, d.y, d.z));
        float* p = cube.face(f).pixel(x, y);
        p[0] = v.x;
        p[1] = v.y;
        p[2] = v.z;
      }
  return cube;
}

glm::vec3 smoothSky(glm::vec3 d) {
  const AnalyticProbe probe;
  const auto v = probe.smooth(Vec3{d.x, d.y, d.z});
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

RenderSettings plainSettings() {
  RenderSettings s;
  s.bloom = false;
  s.toneMap = display::ToneMap::Linear;
  s.showMesh = false;
  return s;
}

// Half floats hold about 11 significant bits: values near 2 are stored within 1e-3.
constexpr double kHalfTol = 2.0 / 1024;

TEST_F(GlTest, SkyboxMatchesTheEnvironmentInEveryDirection) {
  // A smooth sky (bilinear error of the 256 cube well under half precision), two cameras so that
  // the orientation of every axis is checked.
  renderer().setEnvironment(makeCube(256, smoothSky));
  for (auto [yaw, pitch] : {std::pair{0.0f, 0.0f}, std::pair{130.0f, -35.0f}}) {
    RenderSettings s = plainSettings();
    s.camera.yawDegrees = yaw;
    s.camera.pitchDegrees = pitch;
    s.camera.fovYDegrees = 70;
    const int w = 160, h = 96;
    const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
    Image want(w, h, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const glm::vec3 v = smoothSky(s.camera.rayDirection(x + 0.5f, y + 0.5f, w, h));
        for (int c = 0; c < 3; ++c) want.at(x, y, c) = v[c];
      }
    // Threshold: half rounding plus bilinear interpolation of a quadratic over a 256 face;
    // fraction 0: every pixel; cap the same.
    const auto d = compareImages(got, want, 3 * kHalfTol);
    SCOPED_TRACE("yaw " + std::to_string(yaw) + " pitch " + std::to_string(pitch));
    EXPECT_IMAGES_CLOSE(d, 3 * kHalfTol, 0.0, 3 * kHalfTol);
  }
}

// The CPU twin of the mesh pass for analytic spheres: a ray from the eye through each pixel,
// shaded by the nearest sphere's `shade(I, N)` where it hits one, the sky where it misses.
// Pixels whose ray passes within `band` (times the radius) of a silhouette are left out (the
// mesh is a polygon).
struct TracedSphere {
  glm::vec3 centre{0.0f};
  float radius = 1;
  std::function<glm::vec3(glm::vec3, glm::vec3)> shade;
};

Image traceSpheres(const RenderSettings& s, int w, int h, const Environment& env,
                   const std::vector<TracedSphere>& spheres, Image& mask, float band = 0.03f) {
  Image out(w, h, 3);
  mask = Image(w, h, 1);
  const glm::vec3 eye = s.camera.eye();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec3 dir = s.camera.rayDirection(x + 0.5f, y + 0.5f, w, h);
      glm::vec3 v = env(dir);
      float nearest = 1e30f;
      bool keep = true;
      for (const TracedSphere& sp : spheres) {
        const glm::vec3 oc = eye - sp.centre;
        const float b = glm::dot(oc, dir);
        const float closest = glm::length(oc - b * dir);
        if (std::abs(closest - sp.radius) <= band * sp.radius) keep = false;
        if (closest >= sp.radius) continue;
        const float t = -b - std::sqrt(sp.radius * sp.radius - closest * closest);
        if (t <= 0 || t >= nearest) continue;
        nearest = t;
        v = sp.shade(dir, glm::normalize(eye + t * dir - sp.centre));
      }
      mask.at(x, y, 0) = keep ? 1.0f : 0.0f;
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = v[c];
    }
  return out;
}

Image traceSphere(const RenderSettings& s, int w, int h, const Environment& env, Image& mask,
                  float band = 0.03f) {
  TracedSphere unit;
  unit.shade = [&](glm::vec3 I, glm::vec3 N) {
    return display::shadeMaterial(s.material, s.materialParams, I, N, env);
  };
  return traceSpheres(s, w, h, env, {unit}, mask, band);
}

TEST_F(GlTest, MaterialsOnASphereMatchCpuRayTracing) {
  renderer().setEnvironment(makeCube(256, smoothSky));
  renderer().setMesh(preview::makeSphere(256, 128));
  const int w = 192, h = 128;
  for (int m = 0; m <= static_cast<int>(display::Material::Dispersion); ++m) {
    RenderSettings s = plainSettings();
    s.showMesh = true;
    s.material = static_cast<display::Material>(m);
    s.camera.yawDegrees = 25;
    s.camera.pitchDegrees = 15;
    s.materialParams.reflectFactor = m == 0 ? 1.0f : 0.9f;  // a mirror, then a colour mix
    s.materialParams.color = {0.9f, 0.5f, 0.2f};
    const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
    Image mask;
    const Image want = traceSphere(s, w, h, smoothSky, mask);
    const auto d =
        compareImages(got, want, 0.01, [&](int x, int y) { return mask.at(x, y, 0) > 0; });
    SCOPED_TRACE(std::string(display::materialName(s.material)));
    // Threshold 0.01: half rounding plus interpolated normals of a 256 x 128 polygon sphere
    // (angle error about 1e-4 rad, amplified near grazing incidence); fraction 0.5 %: pixels
    // just inside the excluded band; cap 0.1.
    EXPECT_IMAGES_CLOSE(d, 0.01, 0.005, 0.1);
  }
}

TEST_F(GlTest, DispersionRefractsEachChannelWithItsOwnEta) {
  renderer().setEnvironment(makeCube(256, smoothSky));
  renderer().setMesh(preview::makeSphere(256, 128));
  const int w = 128, h = 96;
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::Dispersion;
  s.materialParams.fresnelBias = 0;  // no reflection mixed in: refraction alone
  s.materialParams.fresnelScale = 0;
  const glm::vec3 etas = s.materialParams.etaRgb;
  const Image dispersed = renderer().renderToImage(s, w, h, OutputKind::Linear);
  s.material = display::Material::Refract;
  double separation = 0;
  for (int c = 0; c < 3; ++c) {
    s.materialParams.eta = etas[c];
    const Image refracted = renderer().renderToImage(s, w, h, OutputKind::Linear);
    double worst = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        worst = std::max(worst, std::abs(double(dispersed.at(x, y, c)) - refracted.at(x, y, c)));
    // Identical shader maths on the same pixels: equal to float rounding.
    EXPECT_LE(worst, 1e-4) << "channel " << c << " eta " << etas[c];
    if (c == 1) {
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          separation =
              std::max(separation, std::abs(double(dispersed.at(x, y, 0)) - refracted.at(x, y, 0)));
    }
  }
  // The channels really are bent differently: red with eta_r differs from red with eta_g.
  EXPECT_GT(separation, 0.01);
  // And in the right order: blue bends most (smallest eta), red least.
  EXPECT_GT(etas.r, etas.g);
  EXPECT_GT(etas.g, etas.b);
  const glm::vec3 I = glm::normalize(glm::vec3(0.3f, 0, -1)), N(0, 0, 1);
  const auto deviation = [&](float eta) {
    return std::acos(glm::dot(I, glm::normalize(display::refractDirection(I, N, eta))));
  };
  EXPECT_LT(deviation(etas.r), deviation(etas.g));
  EXPECT_LT(deviation(etas.g), deviation(etas.b));
}

// The GL sampler's cube lookups on the CPU: bilinear within a face (clamped at its edges, where GL
// filters across them: the difference is the sky's change over one texel), trilinear between mip
// levels as textureLod.
glm::vec3 sampleFace(const Cubemap& c, glm::vec3 d) {
  CubeFace f;
  double fs = 0, ft = 0;
  cubeFaceCoordinates(Vec3{d.x, d.y, d.z}, f, fs, ft);
  const float n = static_cast<float>(c.size);
  return display::sampleBilinear(c.face(f), static_cast<float>(fs) * n, static_cast<float>(ft) * n);
}

glm::vec3 sampleChain(const std::vector<Cubemap>& chain, glm::vec3 d, float lod) {
  lod = std::clamp(lod, 0.0f, static_cast<float>(chain.size() - 1));
  const int l0 = static_cast<int>(lod), l1 = std::min(l0 + 1, static_cast<int>(chain.size()) - 1);
  return glm::mix(sampleFace(chain[static_cast<std::size_t>(l0)], d),
                  sampleFace(chain[static_cast<std::size_t>(l1)], d), lod - static_cast<float>(l0));
}

// shadePbr with the lookups the shader makes: the probe, the prefiltered chain, the SH irradiance
// and the DFG table (the renderer's: 64 x 64, 512 points).
struct PbrTwin {
  const Environment& env;
  const preview::ImageBasedLighting& lighting;
  Image dfg = dfgTable(64, 512);
  glm::vec3 operator()(const display::PbrSurface& m, glm::vec3 I, glm::vec3 N) const {
    return display::shadePbr(
        m, I, N, static_cast<int>(lighting.specular.size()), env,
        [&](glm::vec3 d, float lod) { return sampleChain(lighting.specular, d, lod); },
        [&](glm::vec3 n) { return display::irradianceFromSh(lighting.irradianceSh, n); },
        [&](float nv, float r) { return display::sampleDfg(dfg, nv, r); });
  }
};

TEST_F(GlTest, PbrOnASphereMatchesItsCpuTwinAtEveryRoughness) {
  const Cubemap cube = makeCube(256, smoothSky);
  renderer().setEnvironment(cube);
  const preview::ImageBasedLighting lighting = preview::makeLighting(cubemapMipChain(cube));
  renderer().setLighting(lighting);
  renderer().setMesh(preview::makeSphere(256, 128));
  const PbrTwin twin{smoothSky, lighting};
  const int w = 160, h = 112;
  double spread = 0;
  Image previous;
  // Roughness 0.1 blends the mirror into level 1; the others read the chain between levels.
  for (float roughness : {0.0f, 0.1f, 0.35f, 0.7f, 1.0f})
    for (float metallic : {1.0f, 0.0f}) {
      RenderSettings s = plainSettings();
      s.showMesh = true;
      s.material = display::Material::Pbr;
      s.camera.yawDegrees = 25;
      s.camera.pitchDegrees = 15;
      s.materialParams.color = {0.9f, 0.5f, 0.2f};
      s.materialParams.roughness = roughness;
      s.materialParams.metallic = metallic;
      const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
      TracedSphere ball;
      const display::PbrSurface surface = display::pbrSurface(s.materialParams);
      ball.shade = [&](glm::vec3 I, glm::vec3 N) { return twin(surface, I, N); };
      Image mask;
      const Image want = traceSpheres(s, w, h, smoothSky, {ball}, mask);
      const auto d =
          compareImages(got, want, 0.01, [&](int x, int y) { return mask.at(x, y, 0) > 0; });
      SCOPED_TRACE("roughness " + std::to_string(roughness) + " metallic " +
                   std::to_string(metallic));
      // Threshold 0.01 (values 0.2 to 2): half floats, the polygon's normals, and the CPU's
      // bilinear lookups clamped at face edges where GL's are seamless; fraction 1 %: the excluded
      // band's neighbours and face edges; cap 0.1.
      EXPECT_IMAGES_CLOSE(d, 0.01, 0.01, 0.1);
      if (metallic == 1.0f && !previous.empty())
        spread = std::max(spread, compareImages(got, previous, 0.0).worst);
      if (metallic == 1.0f) previous = got;
    }
  // Roughness changes what is drawn (a test of the lookups, not of a constant).
  EXPECT_GT(spread, 0.05);
}

TEST_F(GlTest, WhiteFurnaceARoughWhiteMetalVanishesInAUniformSky) {
  // A uniform sky of radiance 1: a white metal returns exactly 1 at any roughness and angle once
  // the multiple-scattering compensation is in (without it the rim of a rough ball darkens to
  // A + B, about 0.6); a white dielectric within 0.5 % (its Fresnel-weighted diffuse).
  const Cubemap cube = makeCube(64, [](glm::vec3) { return glm::vec3(1.0f); });
  renderer().setEnvironment(cube);
  const preview::ImageBasedLighting lighting = preview::makeLighting(cubemapMipChain(cube));
  renderer().setLighting(lighting);
  renderer().setMesh(preview::makeSphere(256, 128));
  const int w = 128, h = 96;
  for (float metallic : {1.0f, 0.0f})
    for (float roughness : {0.0f, 0.3f, 0.6f, 1.0f}) {
      RenderSettings s = plainSettings();
      s.showMesh = true;
      s.material = display::Material::Pbr;
      s.materialParams.color = glm::vec3(1.0f);
      s.materialParams.roughness = roughness;
      s.materialParams.metallic = metallic;
      const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
      Image one(w, h, 3);
      std::fill(one.pixels.begin(), one.pixels.end(), 1.0f);
      const auto d = compareImages(got, one, metallic == 1.0f ? 3 * kHalfTol : 0.005);
      SCOPED_TRACE("roughness " + std::to_string(roughness) + " metallic " +
                   std::to_string(metallic));
      // Every pixel, sphere and sky alike: the ball is invisible.
      EXPECT_IMAGES_CLOSE(d, metallic == 1.0f ? 3 * kHalfTol : 0.005, 0.0,
                          metallic == 1.0f ? 3 * kHalfTol : 0.005);
    }
}

TEST_F(GlTest, TheSplitScreensLdrSideIsLitByTheEightBitProbe) {
  // A white metal is the furnace on both sides of the divider, each lit by its own probe. A sky of
  // 4 photographed at exposure 0 holds 1 (clipped): 4 left, 1 right. A sky of 0.3 at +1 stop holds
  // 0.6 (153 / 255 exactly), shown halved again: 0.3 on both sides (lit by the HDR chain instead,
  // the LDR side would show 0.15).
  renderer().setMesh(preview::makeSphere(128, 64));
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::Pbr;
  s.materialParams.color = glm::vec3(1.0f);
  s.materialParams.roughness = 0.6f;
  s.split = true;
  s.splitPosition = 0.5f;
  struct Case {
    float sky, stops, hdrSide, ldrSide;
  };
  for (const Case& k : {Case{4.0f, 0.0f, 4.0f, 1.0f}, Case{0.3f, 1.0f, 0.3f, 0.3f}}) {
    const Cubemap cube = makeCube(32, [&](glm::vec3) { return glm::vec3(k.sky); });
    renderer().setEnvironment(cube, {}, k.stops);
    const std::vector<Cubemap> mips = cubemapMipChain(cube);
    const preview::ImageBasedLighting hdr = preview::makeLighting(mips);
    const preview::ImageBasedLighting ldr = preview::makeLdrLighting(mips, k.stops);
    renderer().setLighting(hdr);  // no LDR lighting: refused, not lit wrongly
    EXPECT_THROW(renderer().renderToImage(s, 96, 64, OutputKind::Linear), Error);
    renderer().setLighting(hdr, &ldr);
    const Image got = renderer().renderToImage(s, 96, 64, OutputKind::Linear);
    // Sphere pixels either side of the divider (the sphere covers the centre).
    EXPECT_NEAR(got.at(40, 32, 1), k.hdrSide, 4 * kHalfTol * k.hdrSide)
        << "HDR side, sky " << k.sky;
    EXPECT_NEAR(got.at(56, 32, 1), k.ldrSide, 0.004) << "LDR side, sky " << k.sky;
  }
}

RenderSettings chromeGrey(float yaw, float pitch) {
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::ChromeGrey;
  s.camera.yawDegrees = yaw;
  s.camera.pitchDegrees = pitch;
  return s;
}

TEST_F(GlTest, ChromeGreyShowsAChromeBallLeftAndAnEighteenPercentGreyBallRight) {
  const int w = 192, h = 96;
  const auto balls = display::referenceBalls();
  // A uniform sky first: the grey ball is 0.18 everywhere, the chrome 0.6 facing the camera.
  {
    const Cubemap cube = makeCube(64, [](glm::vec3) { return glm::vec3(1.0f); });
    renderer().setEnvironment(cube);
    renderer().setLighting(preview::makeLighting(cubemapMipChain(cube)));
    const RenderSettings s = chromeGrey(0, 0);
    const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
    // Where each ball's centre lands: along the camera's right axis, left then right.
    const glm::mat4 vp = s.camera.projection(static_cast<float>(w) / h) * s.camera.view();
    const glm::vec3 right = s.camera.right();
    std::array<int, 2> px{};
    for (int i = 0; i < 2; ++i) {
      const glm::vec4 c = vp * glm::vec4(balls[static_cast<std::size_t>(i)].offset * right, 1.0f);
      px[static_cast<std::size_t>(i)] = static_cast<int>((c.x / c.w * 0.5f + 0.5f) * w);
      const float v = got.at(px[static_cast<std::size_t>(i)], h / 2, 1);
      if (i == 0)
        EXPECT_NEAR(v, display::kChromeBallF0, 0.01) << "chrome ball centre at x " << px[0];
      else
        EXPECT_NEAR(v, display::kGreyBallAlbedo, 2e-3) << "grey ball centre at x " << px[1];
    }
    EXPECT_LT(px[0], w / 2);
    EXPECT_GT(px[1], w / 2);
    EXPECT_NEAR(got.at(2, 2, 1), 1.0f, kHalfTol);  // the sky beside them
  }
  // Then the smooth sky against the CPU twin of both balls.
  const Cubemap cube = makeCube(256, smoothSky);
  renderer().setEnvironment(cube);
  const preview::ImageBasedLighting lighting = preview::makeLighting(cubemapMipChain(cube));
  renderer().setLighting(lighting);
  const PbrTwin twin{smoothSky, lighting};
  const RenderSettings s = chromeGrey(40, 10);
  const Image got = renderer().renderToImage(s, w, h, OutputKind::Linear);
  const glm::vec3 right = s.camera.right();
  std::vector<TracedSphere> spheres;
  for (const display::ReferenceBall& b : balls) {
    TracedSphere t;
    t.centre = b.offset * right;
    t.radius = b.radius;
    const display::PbrSurface surface = b.surface;
    t.shade = [&twin, surface](glm::vec3 I, glm::vec3 N) { return twin(surface, I, N); };
    spheres.push_back(t);
  }
  Image mask;
  const Image want = traceSpheres(s, w, h, smoothSky, spheres, mask, 0.06f);
  const auto d = compareImages(got, want, 0.01, [&](int x, int y) { return mask.at(x, y, 0) > 0; });
  // As the pbr test; the band is wider because the balls' 128 x 64 polygon spheres are coarser.
  EXPECT_IMAGES_CLOSE(d, 0.01, 0.01, 0.1);
}

TEST_F(GlTest, APbrMaterialWithoutLightingIsOneClearError) {
  preview::Renderer fresh;
  fresh.setEnvironment(makeCube(16, smoothSky));
  fresh.setMesh(preview::makeSphere(16, 8));
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::Pbr;
  try {
    fresh.renderToImage(s, 16, 16, OutputKind::Linear);
    ADD_FAILURE() << "rendered pbr without lighting";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("prefiltered lighting"), std::string::npos) << e.what();
  }
}

// Black sky with a small sun straight ahead (-Z): its image sits on the screen centre, which is
// a corner of every bloom level's grid when the size is a power of two.
Cubemap sunCube(float value, float radiusDegrees, glm::vec3 sunDir = {0, 0, -1}, float sky = 0.0f,
                int faceSize = 256) {
  const float cosR = std::cos(glm::radians(radiusDegrees));
  const glm::vec3 sd = glm::normalize(sunDir);
  return makeCube(faceSize, [&](glm::vec3 d) {
    return glm::dot(d, sd) > cosR ? glm::vec3(value) : glm::vec3(sky);
  });
}

// The bloom as the real composite adds it: a Linear output (exposure 0) minus the scene buffer,
// over the intensity. No test-only path: what the screen gets, read back.
Image addedBloom(const Image& out, const Image& scene, float intensity) {
  Image bloom(out.width, out.height, 3);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 3; ++c)
        bloom.at(x, y, c) = (out.at(x, y, c) - scene.at(x, y, c)) / intensity;
  return bloom;
}

// One render (Linear output) with the bloom the composite added, the CPU twin's bloom of the
// scene buffer, and the twin's peak.
struct BloomRun {
  Image out, scene, gpu, cpu;
  double peak = 0;
};
BloomRun renderWithBloom(preview::Renderer& r, const RenderSettings& s, int w, int h) {
  BloomRun run;
  run.out = r.renderToImage(s, w, h, OutputKind::Linear);
  run.scene = r.readSceneBuffer();
  run.gpu = addedBloom(run.out, run.scene, s.bloomIntensity);
  run.cpu = display::computeBloom(run.scene, s.bloomThreshold);
  for (float v : run.cpu.pixels) run.peak = std::max(run.peak, double(v));
  return run;
}

TEST_F(GlTest, BloomMatchesItsCpuTwinSpreadsSymmetricallyAndAddsItsIntensity) {
  renderer().setEnvironment(sunCube(1000, 1.5f));
  const int w = 256, h = 256;
  RenderSettings s = plainSettings();
  s.bloom = true;
  s.bloomIntensity = 0.25f;
  s.bloomThreshold = 1.0f;
  const BloomRun run = renderWithBloom(renderer(), s, w, h);
  const Image &out = run.out, &scene = run.scene, &gpu = run.gpu, &cpu = run.cpu;
  const double peak = run.peak;
  ASSERT_GT(peak, 0);
  // The GPU keeps the levels in half floats: 1e-3 of the peak.
  const auto d = compareImages(gpu, cpu, 2e-3 * peak);
  EXPECT_IMAGES_CLOSE(d, 2e-3 * peak, 0.0, 2e-3 * peak);

  // Symmetric about the centre, in x and in y.
  double asymmetry = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        asymmetry =
            std::max(asymmetry, std::abs(double(gpu.at(x, y, c)) - gpu.at(w - 1 - x, y, c)));
        asymmetry =
            std::max(asymmetry, std::abs(double(gpu.at(x, y, c)) - gpu.at(x, h - 1 - y, c)));
      }
  EXPECT_LE(asymmetry, 2e-3 * peak) << "peak " << peak;

  // Energy: the bloom carries the bright pass's energy, and the composite adds intensity x it.
  const Image bright = display::brightPassImage(scene, s.bloomThreshold);
  const double brightEnergy = display::imageEnergy(bright, 1, w, h);
  const double bloomEnergy = display::imageEnergy(gpu, 1, w, h);
  double added = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) added += double(out.at(x, y, 1)) - scene.at(x, y, 1);
  const double addedEnergy = added;  // imageEnergy's unit: the sum over full-resolution texels
  // 0.5 %: half-float levels; the sun is far from the borders, where clamping would lose energy.
  EXPECT_NEAR(bloomEnergy / brightEnergy, 1.0, 5e-3)
      << "bloom " << bloomEnergy << " bright " << brightEnergy;
  EXPECT_NEAR(addedEnergy / brightEnergy, s.bloomIntensity, 5e-3 * s.bloomIntensity)
      << "added " << addedEnergy << " bright " << brightEnergy;
  std::printf(
      "bloom: %d levels, energy ratio %.5f, added / bright %.5f (intensity %.2f), asymmetry %.2g "
      "of peak\n",
      renderer().bloomLevels(), bloomEnergy / brightEnergy, addedEnergy / brightEnergy,
      s.bloomIntensity, asymmetry / peak);
}

// The scene passes write the bright pass themselves (lib/bright_output.glsl): the mesh's pixels
// too. A chrome sphere reflecting a sun and a bright sky, over a dim background: the bloom must
// be the CPU twin's bloom of what the screen shows, mesh and sky alike.
TEST_F(GlTest, TheMeshPassWritesTheBrightPassOfWhatItShows) {
  renderer().setEnvironment(sunCube(800, 4.0f, {0.3f, 0.4f, 1.0f}, 0.5f, 128));
  renderer().setMesh(preview::makeSphere(96, 48));
  const int w = 192, h = 128;
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::Reflect;
  s.bloom = true;
  s.bloomIntensity = 0.5f;
  s.bloomThreshold = 1.0f;
  const BloomRun run = renderWithBloom(renderer(), s, w, h);
  ASSERT_GT(run.peak, 1.0) << "the sphere's reflection of the sun must bloom";
  const auto d = compareImages(run.gpu, run.cpu, 2e-3 * run.peak);
  std::printf("mesh bloom: peak %.3g, worst %.3g of it against the twin\n", run.peak,
              d.worst / run.peak);
  EXPECT_IMAGES_CLOSE(d, 2e-3 * run.peak, 0.0, 2e-3 * run.peak);
}

TEST_F(GlTest, NothingBelowTheThresholdBlooms) {
  // Everything at or below the threshold (the sky 0.9, the "sun" exactly 1.0).
  renderer().setEnvironment(sunCube(1.0f, 10.0f, {0, 0, -1}, 0.9f));
  RenderSettings s = plainSettings();
  s.bloom = true;
  s.bloomIntensity = 1.0f;
  s.bloomThreshold = 1.0f;
  const int w = 128, h = 128;
  const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
  const Image scene = renderer().readSceneBuffer();
  const Image bloom = addedBloom(out, scene, s.bloomIntensity);
  double most = 0;
  for (float v : bloom.pixels) most = std::max(most, double(std::abs(v)));
  EXPECT_EQ(most, 0.0);
  const auto d = compareImages(out, scene, 0.0);
  EXPECT_EQ(d.worst, 0.0) << d.describe();
}

TEST_F(GlTest, AMovingSunDoesNotFlicker) {
  // A sun about two pixels wide (in a 1024 cube, a few texels), moved by fractions of a pixel: the
  // bloom's energy follows the bright pass's exactly, so the glow neither pops nor pulses.
  const int w = 256, h = 256;
  RenderSettings s = plainSettings();
  s.bloom = true;
  s.bloomIntensity = 0.1f;
  s.bloomThreshold = 1.0f;
  s.camera.fovYDegrees = 60;
  double lo = 1e300, hi = 0, peakLo = 1e300, peakHi = 0;
  for (int step = 0; step < 5; ++step) {
    const float a = glm::radians(0.05f * static_cast<float>(step));
    renderer().setEnvironment(sunCube(5e4f, 0.25f, {std::sin(a), 0.0f, -std::cos(a)}, 0.0f, 1024));
    const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
    const Image scene = renderer().readSceneBuffer();
    const Image bloom = addedBloom(out, scene, s.bloomIntensity);
    const double ratio =
        display::imageEnergy(bloom, 1, w, h) /
        display::imageEnergy(display::brightPassImage(scene, s.bloomThreshold), 1, w, h);
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
    double peak = 0;
    for (float v : bloom.pixels) peak = std::max(peak, double(v));
    peakLo = std::min(peakLo, peak);
    peakHi = std::max(peakHi, peak);
  }
  std::printf("moving sun: bloom / bright energy %.5f .. %.5f, bloom peak %.4g .. %.4g\n", lo, hi,
              peakLo, peakHi);
  // 0.5 %: half-float levels.
  EXPECT_NEAR(lo, 1.0, 5e-3);
  EXPECT_NEAR(hi, 1.0, 5e-3);
}

// Rows reversed: the scene buffer is read with row 0 at the top, the CPU twins work in GL's
// texture space (row 0 at the bottom), where directions on screen have y up.
Image flipped(const Image& image) {
  Image out(image.width, image.height, image.channels);
  for (int y = 0; y < image.height; ++y)
    std::copy_n(image.pixel(0, image.height - 1 - y),
                static_cast<std::size_t>(image.width) * image.channels, out.pixel(0, y));
  return out;
}

// The image of the bright pass an effect reads (display/lens.h), from the scene buffer, in GL's
// rows.
Image streakSourceOf(const Image& scene, float threshold) {
  return display::streakSource(display::brightPassImage(flipped(scene), threshold));
}
Image flareSourceOf(const Image& scene, float threshold) {
  return display::flareSource(display::brightPassImage(flipped(scene), threshold));
}

double addedLuminance(const Image& added, int x, int y) {
  return 0.2126 * added.at(x, y, 0) + 0.7152 * added.at(x, y, 1) + 0.0722 * added.at(x, y, 2);
}

TEST_F(GlTest, StreaksMatchTheirCpuTwinGrowInTheirDirectionsAndAddTheirIntensity) {
  // A small sun on the screen centre; 768 x 768, so that the quarter-resolution streak image
  // (192 texels) holds the whole 64-texel streak on every side.
  renderer().setEnvironment(sunCube(1000, 0.6f));
  const int w = 768, h = 768;
  // 3 directions (odd: a streak drawn the wrong way round is not another one's), and 6 (two
  // groups of the renderer's four-at-a-time passes).
  for (const auto& [count, angle] : {std::pair{3, 30.0f}, std::pair{6, 10.0f}}) {
    SCOPED_TRACE(std::to_string(count) + " directions");
    RenderSettings s = plainSettings();
    s.bloomThreshold = 1.0f;
    s.streaks.intensity = 0.5f;
    s.streaks.count = count;
    s.streaks.angleDegrees = angle;
    const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
    const Image scene = renderer().readSceneBuffer();
    const Image gpu = flipped(addedBloom(out, scene, s.streaks.intensity));  // GL's rows, y up
    const Image cpu = display::magnify(
        display::computeStreaks(streakSourceOf(scene, s.bloomThreshold), s.streaks), w, h, 1.0f);
    double peak = 0;
    for (float v : cpu.pixels) peak = std::max(peak, double(v));
    ASSERT_GT(peak, 0);
    // 4e-3 of the peak: the level and each of the three passes are stored as half floats (2.3e-3
    // measured, at the sun).
    const auto d = compareImages(gpu, cpu, 4e-3 * peak);
    EXPECT_IMAGES_CLOSE(d, 4e-3 * peak, 0.0, 4e-3 * peak);

    // Energy: the composite adds intensity x the bright pass's energy (no streak reaches a border).
    const double bright =
        display::imageEnergy(display::brightPassImage(scene, s.bloomThreshold), 1, w, h);
    double added = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) added += double(out.at(x, y, 1)) - scene.at(x, y, 1);
    EXPECT_NEAR(added / bright, s.streaks.intensity, 1e-2 * s.streaks.intensity)
        << "added " << added << " bright " << bright;

    // Along each direction the streak falls as a^t per quarter-resolution texel (4 pixels): from
    // 40 to 200 pixels out by a^40; past 64 texels (256 pixels) there is none. Between the
    // directions there is none either.
    const float a = s.streaks.attenuation;
    auto along = [&](glm::vec2 dir, float r) {
      const int x = static_cast<int>(std::floor(w / 2.0f + dir.x * r)),
                y = static_cast<int>(std::floor(h / 2.0f + dir.y * r));
      return addedLuminance(gpu, x, y);
    };
    for (int k = 0; k < s.streaks.count; ++k) {
      const glm::vec2 dir = display::streakDirection(s.streaks, k);
      const double at40 = along(dir, 40), at200 = along(dir, 200), at300 = along(dir, 300);
      const double between = along(
          display::streakDirection({0, 2 * s.streaks.count, s.streaks.angleDegrees, a}, 2 * k + 1),
          100);
      std::printf(
          "streak %d (%.0f degrees): 200 px / 40 px %.4f (a^40 = %.4f), 300 px / 40 px %.2g, "
          "between / on %.2g\n",
          k, s.streaks.angleDegrees + 360.0f * k / s.streaks.count, at200 / at40,
          std::pow(a, 40.0f), at300 / at40, between / along(dir, 100));
      EXPECT_NEAR(at200 / at40, std::pow(a, 40.0f), 0.05 * std::pow(a, 40.0f)) << "direction " << k;
      EXPECT_LT(at300, 1e-3 * at40) << "direction " << k;
      EXPECT_LT(between, 1e-3 * along(dir, 100)) << "direction " << k;
    }
  }
}

TEST_F(GlTest, LensFlareMatchesItsCpuTwinAndPutsGhostsAtTheMirroredPositions) {
  // A sun up and to the right of the centre; its ghosts lie on the line through the centre, at
  // flareGhostPosition (lens.h).
  renderer().setEnvironment(sunCube(1e4f, 0.8f, {0.2f, 0.12f, -1.0f}));
  const int w = 512, h = 384;
  RenderSettings s = plainSettings();
  s.bloomThreshold = 1.0f;
  s.flare.intensity = 0.5f;
  s.flare.ghosts = 3;
  s.flare.dispersal = 0.3f;
  s.flare.haloWidth = 0.45f;
  const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
  const Image scene = renderer().readSceneBuffer();
  const Image gpu = flipped(addedBloom(out, scene, s.flare.intensity));
  const int levelCount = display::bloomLevelCount(w, h);
  const auto sizes = display::bloomLevelSizes(w, h);
  const auto& target = sizes[static_cast<std::size_t>(display::streakSourceLevel(levelCount))];
  const float aspect = static_cast<float>(w) / static_cast<float>(h);
  auto cpuFlare = [&](const display::FlareParams& p) {
    return display::magnify(display::computeFlare(flareSourceOf(scene, s.bloomThreshold), target[0],
                                                  target[1], p, aspect),
                            w, h, 1.0f);
  };
  const Image cpu = cpuFlare(s.flare);
  double peak = 0;
  for (float v : cpu.pixels) peak = std::max(peak, double(v));
  ASSERT_GT(peak, 0);
  const auto d = compareImages(gpu, cpu, 3e-3 * peak);
  EXPECT_IMAGES_CLOSE(d, 3e-3 * peak, 0.0, 3e-3 * peak);

  // Where each ghost's light should be centred, from lens.h's formulas alone: every ghost reads
  // the sun's blob in the flare's source level, weighted by the falloff^2 at each of its texels,
  // and maps it linearly (flareGhostPosition), so ghost i is centred on the image of the blob's
  // weighted centroid. Green only: red and blue are shifted apart by the chromatic offset.
  const Image level = flareSourceOf(scene, s.bloomThreshold);
  double sx = 0, sy = 0, sw = 0;
  for (int y = 0; y < level.height; ++y)
    for (int x = 0; x < level.width; ++x) {
      const double u = (x + 0.5) / level.width, v = (y + 0.5) / level.height;
      const double f = std::max(0.0, 1.0 - std::hypot(0.5 - u, 0.5 - v) / std::sqrt(0.5));
      const double l = level.at(x, y, 1) * std::pow(f, double(display::kGhostFalloffPower));
      sx += l * u, sy += l * v, sw += l;
    }
  ASSERT_GT(sw, 0);
  const glm::vec2 sun(static_cast<float>(sx / sw), static_cast<float>(sy / sw));
  // Without the halo, the centroid of the added green within 16 pixels of each prediction is
  // within 1.5 pixels of it (ghosts that land off the screen, or within 24 pixels of its edge,
  // are left out: ghost 0, mirrored through the centre, is always checked).
  display::FlareParams ghostsOnly = s.flare;
  ghostsOnly.haloWidth = 0;
  s.flare = ghostsOnly;
  const Image ghosts = flipped(
      addedBloom(renderer().renderToImage(s, w, h, OutputKind::Linear), scene, s.flare.intensity));
  int checked = 0;
  for (int i = 0; i < s.flare.ghosts; ++i) {
    const glm::vec2 q = display::flareGhostPosition(sun, i, s.flare.dispersal) * glm::vec2(w, h);
    if (q.x < 24 || q.y < 24 || q.x > w - 24 || q.y > h - 24) {
      EXPECT_NE(i, 0);
      continue;
    }
    double cx = 0, cy = 0, cw = 0;
    for (int y = int(q.y) - 16; y < int(q.y) + 16; ++y)
      for (int x = int(q.x) - 16; x < int(q.x) + 16; ++x) {
        const double l = ghosts.at(x, y, 1);
        cx += l * (x + 0.5), cy += l * (y + 0.5), cw += l;
      }
    std::printf("ghost %d: predicted (%.1f, %.1f), centroid (%.1f, %.1f), light %.3g\n", i, q.x,
                q.y, cx / cw, cy / cw, cw);
    ASSERT_GT(cw, 0) << "no light at ghost " << i;
    EXPECT_NEAR(cx / cw, q.x, 1.5) << "ghost " << i;
    EXPECT_NEAR(cy / cw, q.y, 1.5) << "ghost " << i;
    ++checked;
  }
  EXPECT_GE(checked, 2) << "the sun should put at least two ghosts well inside the screen";
  // And the ghosts are all there is without the halo: the CPU twin without it matches too.
  const auto dg = compareImages(ghosts, cpuFlare(ghostsOnly), 3e-3 * peak);
  EXPECT_IMAGES_CLOSE(dg, 3e-3 * peak, 0.0, 3e-3 * peak);
}

TEST_F(GlTest, DepthOfFieldSpreadsAPointAtInfinityToItsCircleAndKeepsThePlaneInFocusSharp) {
  // A sun 0.8 degrees across straight ahead, no mesh: at f/4 focused at 3 units, its circle of
  // confusion (display::circleOfConfusion, at infinity) is a disc about 16 pixels across.
  renderer().setEnvironment(sunCube(1000, 0.4f));
  const int w = 512, h = 512;
  RenderSettings s = plainSettings();
  s.dof.fNumber = 4;
  s.dof.focus = 3;
  const float diameter = display::circleOfConfusion(
      s.dof, 3, std::numeric_limits<float>::infinity(), s.camera.fovYDegrees, h);
  const Image blurred = renderer().renderToImage(s, w, h, OutputKind::Linear);
  s.dof.fNumber = 0;
  const Image sharp = renderer().renderToImage(s, w, h, OutputKind::Linear);
  // The light's mean squared distance from the screen centre, and its sum. Under a convolution
  // these add: a uniform disc of radius R adds R^2 / 2, so the blur's disc radius is
  // sqrt(2 (blurred - sharp)), whatever the sun's own profile.
  auto moment = [&](const Image& im, double& energy) {
    double r2 = 0;
    energy = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double l = addedLuminance(im, x, y), dx = x + 0.5 - w / 2.0, dy = y + 0.5 - h / 2.0;
        energy += l, r2 += l * (dx * dx + dy * dy);
      }
    return r2 / energy;
  };
  double sharpEnergy = 0, blurredEnergy = 0;
  const double sharpR2 = moment(sharp, sharpEnergy), blurredR2 = moment(blurred, blurredEnergy);
  const double radius = std::sqrt(2 * (blurredR2 - sharpR2));
  std::printf(
      "depth of field: circle of confusion %.2f px across (radius %.2f); the blur's disc radius "
      "%.2f px (the "
      "sun's rms radius %.2f px); energy blurred / sharp %.4f\n",
      diameter, diameter / 2, radius, std::sqrt(sharpR2), blurredEnergy / sharpEnergy);
  ASSERT_GT(diameter, 12.0f);
  // 10 %: the blur is gathered at half resolution, 48 taps.
  EXPECT_NEAR(radius, diameter / 2, 0.1 * diameter / 2);
  // 5 %: each texel's gather is normalised over the taps that cover it.
  EXPECT_NEAR(blurredEnergy / sharpEnergy, 1.0, 0.05);

  // A sphere in front of a striped sky, focused on its front (2 units away): the middle of the
  // sphere is the sharp picture to half-float rounding; the sky behind it is not.
  renderer().setEnvironment(makeCube(
      128, [](glm::vec3 d) { return glm::vec3(std::sin(40.0f * d.x) > 0 ? 1.5f : 0.5f); }));
  renderer().setMesh(preview::makeSphere(64, 32));
  RenderSettings m = plainSettings();
  m.showMesh = true;
  m.material = display::Material::Reflect;
  m.dof.fNumber = 2;
  m.dof.focus = 2;
  const Image focused = renderer().renderToImage(m, 256, 256, OutputKind::Linear);
  m.dof.fNumber = 0;
  const Image reference = renderer().renderToImage(m, 256, 256, OutputKind::Linear);
  double inFocus = 0, sky = 0;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      for (int c = 0; c < 3; ++c) {
        const double d = std::abs(focused.at(x, y, c) - reference.at(x, y, c)) /
                         std::max(1e-3f, reference.at(x, y, c));
        if (std::hypot(x - 128.0, y - 128.0) < 12) inFocus = std::max(inFocus, d);
        if (x < 12 || y < 12) sky = std::max(sky, d);
      }
  std::printf("depth of field: in focus, worst relative change %.2g; the sky at the border, %.2g\n",
              inFocus, sky);
  EXPECT_LE(inFocus, 2e-3);
  EXPECT_GT(sky, 0.02);
}

// A sky whose luminance spans 2^-8 .. 2^8 across the view, coloured, for the tone maps.
glm::vec3 rampSky(glm::vec3 d) {
  const float l = std::exp2(14.0f * d.x + 4.0f * d.y);
  return l * glm::vec3(1.0f, 0.7f + 0.3f * d.y, 0.5f + 0.5f * d.z * d.z);
}

TEST_F(GlTest, EachToneMapMatchesItsCpuTwinWithin1Over255) {
  renderer().setEnvironment(makeCube(128, rampSky));
  const int w = 160, h = 96;
  for (int op = 0; op < static_cast<int>(display::ToneMap::Count); ++op) {
    RenderSettings s = plainSettings();
    s.toneMap = static_cast<display::ToneMap>(op);
    s.toneMapParams.exposureStops = 0.7f;
    s.toneMapParams.whitePoint = 6.0f;
    s.camera.fovYDegrees = 80;
    const Image got = renderer().renderToImage(s, w, h, OutputKind::Display);
    const Image scene = renderer().readSceneBuffer();
    Image want(w, h, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const glm::vec3 c(scene.at(x, y, 0), scene.at(x, y, 1), scene.at(x, y, 2));
        const glm::vec3 v =
            display::displayEncode(display::applyToneMap(s.toneMap, s.toneMapParams, c));
        for (int k = 0; k < 3; ++k) want.at(x, y, k) = v[k];
      }
    const auto d = compareImages(got, want, 1.0 / 255);
    SCOPED_TRACE(std::string(display::toneMapName(s.toneMap)));
    EXPECT_IMAGES_CLOSE(d, 1.0 / 255, 0.0, 1.0 / 255);
  }
}

TEST_F(GlTest, OneStopMoreExposureDoublesTheLinearOutput) {
  renderer().setEnvironment(makeCube(128, rampSky));
  RenderSettings s = plainSettings();
  s.bloom = true;  // bloom is scene-linear too: it doubles with the rest
  const Image base = renderer().renderToImage(s, 96, 64, OutputKind::Linear);
  s.toneMapParams.exposureStops = 1.0f;
  const Image brighter = renderer().renderToImage(s, 96, 64, OutputKind::Linear);
  double worst = 0;
  for (std::size_t i = 0; i < base.pixels.size(); ++i)
    worst = std::max(worst, std::abs(double(brighter.pixels[i]) / (2.0 * base.pixels[i]) - 1.0));
  EXPECT_LE(worst, 1e-6);  // exp2(1) times the same float values: exact up to float rounding
}

// Under the split screen the chain draws only the columns that reach the HDR side
// (display::bloomSplitColumns). Left of the divider the bloom must be the CPU twin's bloom of
// the HDR side alone: a sun straddling the divider, a bright sky, and the HDR buffer's undrawn
// right half still holding the unsplit render (which must not leak in). 250 wide: the levels
// are not exact halves.
TEST_F(GlTest, TheSplitScreensBloomIsTheHdrSidesAloneOverTheColumnsItComputes) {
  renderer().setEnvironment(sunCube(500, 2.0f, {0.03f, 0, -1}, 2.0f));
  const int w = 250, h = 96;
  RenderSettings s = plainSettings();
  s.bloom = true;
  s.bloomIntensity = 0.5f;
  s.bloomThreshold = 1.0f;
  renderer().renderToImage(s, w, h, OutputKind::Linear);  // fills the whole buffer
  s.split = true;
  s.splitPosition = 0.5f;
  const int splitX = w / 2;
  const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
  const Image scene = renderer().readSceneBuffer();
  const Image gpu = addedBloom(out, scene, s.bloomIntensity);
  const Image cpu = display::computeBloom(scene, s.bloomThreshold, splitX);
  const Image leaky = display::computeBloom(scene, s.bloomThreshold);
  double peak = 0, leak = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < splitX; ++x) {
      peak = std::max(peak, double(cpu.at(x, y, 1)));
      leak = std::max(leak, std::abs(double(leaky.at(x, y, 1)) - cpu.at(x, y, 1)));
    }
  ASSERT_GT(leak, 0.05 * peak) << "the right half's light would show if it leaked";
  // Half-float levels, as in the unsplit comparison.
  const auto d = compareImages(gpu, cpu, 2e-3 * peak, [&](int x, int) { return x < splitX; });
  std::printf(
      "split bloom: worst %.3g of the peak against the twin; unmasked would differ by %.3g\n",
      d.worst / peak, leak / peak);
  EXPECT_IMAGES_CLOSE(d, 2e-3 * peak, 0.0, 2e-3 * peak);
}

TEST_F(GlTest, TheHdrBufferKeepsValuesAboveOneAndTheLdrSideIsTheEightBitPhotograph) {
  // A sky from 1/16 to 16 (values on both sides of 1), its 8-bit photograph taken at -1 stop. The
  // LDR side must show, pixel by pixel, what that photograph holds: the HDR render's value v
  // (from an unsplit render) times 2^-1, clamped to [0, 1], in 8-bit steps, times 2 again. The
  // cube is coarse against the screen, so both sides read level 0 bilinearly; quantising texels
  // before the lookup and the 8-bit target after it make 1.5 codes of difference at most, away
  // from the clip.
  auto sky = [](glm::vec3 d) {
    return std::exp2(3.0f * d.x + 1.0f * d.y) * glm::vec3(1.0f, 0.8f, 0.6f);
  };
  const float stops = -1.0f;
  renderer().setEnvironment(makeCube(32, sky), {}, stops);
  RenderSettings s = plainSettings();
  s.camera.fovYDegrees = 100;
  s.camera.yawDegrees = -10;
  const int w = 256, h = 128;
  const Image whole = renderer().renderToImage(s, w, h, OutputKind::Linear);
  s.split = true;
  s.splitPosition = 0.5f;
  const Image out = renderer().renderToImage(s, w, h, OutputKind::Linear);
  double leftMax = 0, worst = 0;
  int clipped = 0, below = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double v = whole.at(x, y, c);
        if (x < w / 2) {
          leftMax = std::max(leftMax, double(out.at(x, y, c)));
          continue;
        }
        if (x < w / 2 + 2) continue;  // the divider's column
        const double exposed = v * std::exp2(stops);
        // Within 10 % of the clip a texel on the far side of it is in the bilinear mix: left out.
        if (exposed > 0.9 && exposed < 1.1) continue;
        const double want =
            std::round(std::clamp(exposed, 0.0, 1.0) * 255) / 255 * std::exp2(-stops);
        exposed >= 1.0 ? ++clipped : ++below;
        worst = std::max(worst, std::abs(out.at(x, y, c) - want) / std::exp2(-stops) * 255);
      }
  std::printf(
      "LDR side against the 8-bit photograph: worst %.2f codes over %d clipped and %d unclipped "
      "values\n",
      worst, clipped, below);
  EXPECT_GT(leftMax, 1.5) << "the RGBA16F buffer clipped at 1";
  EXPECT_GT(clipped, 1000);  // both sides of 1 are in view
  EXPECT_GT(below, 1000);
  EXPECT_LE(worst, 1.5);
  // Left of the divider the render equals the unsplit one.
  const auto d = compareImages(out, whole, 0.0, [&](int x, int) { return x < w / 2; });
  EXPECT_EQ(d.worst, 0.0) << d.describe();
}

TEST_F(GlTest, AutoExposureMetersTheSceneAndAdaptsOverTime) {
  // A sky whose luminance spans 2^-8 .. 2^8 across the view: its log-average is that of no single
  // pixel (the centre's is checked to be over a stop away), so a meter that read one pixel, or a
  // reduction that lost the grid's cells, would be off. At 256 x 128 the GPU's grid has one cell
  // per pixel, so the CPU twin's log-average of the scene buffer is the same sum.
  renderer().setEnvironment(makeCube(128, rampSky));
  RenderSettings s = plainSettings();
  s.autoExposure = true;
  s.adaptation.tauSeconds = 0.5f;
  s.camera.yawDegrees = 50;  // an asymmetric view: the centre is not the average
  s.camera.pitchDegrees = 20;
  const int w = 256, h = 128;
  renderer().renderToImage(s, w, h, OutputKind::Linear, -1.0);  // reset: adapted at once
  const Image scene = renderer().readSceneBuffer();
  const float logAverage = std::log(display::logAverageLuminance(scene));
  const float target = display::autoExposureStops(logAverage, s.adaptation);
  const float* c = scene.pixel(w / 2, h / 2);
  const float centre = display::autoExposureStops(
      std::log(1e-4f + display::luminance(glm::vec3(c[0], c[1], c[2]))), s.adaptation);
  std::printf(
      "auto-exposure: %.4f stops from the log-average, %.4f from the centre pixel, GPU %.4f\n",
      target, centre, renderer().lastExposureStops());
  EXPECT_GT(std::abs(centre - target), 1.0f) << "the scene must not be metered right by one pixel";
  EXPECT_NEAR(renderer().lastExposureStops(), target, 2e-3);
  // The sky drops by 4 stops: frame by frame the exposure follows the closed form
  // target' + (target - target') exp(-t / tau), however the time is split.
  const Cubemap darker = makeCube(128, [](glm::vec3 d) { return rampSky(d) / 16.0f; });
  renderer().setEnvironment(darker);
  Image dimmed = scene;
  for (float& v : dimmed.pixels) v /= 16.0f;
  const float newTarget =
      display::autoExposureStops(std::log(display::logAverageLuminance(dimmed)), s.adaptation);
  std::printf("auto-exposure after the sky drops 4 stops: target %.4f\n", newTarget);
  // (Less than 4 stops: the dim pixels near the log's epsilon, 1e-4, move less.) Neither target
  // is at a limit, so the closed form is tested, not a clamp.
  EXPECT_GT(newTarget - target, 1.0f);
  EXPECT_LT(newTarget, s.adaptation.maxStops - 1.0f);
  double t = 0;
  for (double dt : {0.1, 0.05, 0.2, 0.15}) {
    renderer().renderToImage(s, w, h, OutputKind::Linear, dt);
    t += dt;
    const float want = newTarget + (target - newTarget) *
                                       static_cast<float>(std::exp(-t / s.adaptation.tauSeconds));
    EXPECT_NEAR(renderer().lastExposureStops(), want, 3e-3) << "after " << t << " s";
  }
}

}  // namespace
}  // namespace probe::test

namespace probe::test {
namespace {

TEST_F(GlTest, OcioViewsOnTheGpuMatchOpenColorIOsCpuProcessor) {
  namespace OCIO = OCIO_NAMESPACE;
  const std::string config = std::string(PROBE_SOURCE_DIR) + "/samples/ocio/config.ocio";
  auto cfg = OCIO::Config::CreateFromFile(config.c_str());
  renderer().setEnvironment(makeCube(128, rampSky));
  const int w = 160, h = 96;
  for (const char* view : {"Standard", "Log", "Raw"}) {
    renderer().setOcioView({config, "sRGB", view});
    RenderSettings s = plainSettings();
    s.useOcio = true;
    s.toneMapParams.exposureStops = -1.5f;
    s.camera.fovYDegrees = 80;
    const Image got = renderer().renderToImage(s, w, h, OutputKind::Display);
    Image want = renderer().readSceneBuffer();
    for (float& v : want.pixels) v *= std::exp2(s.toneMapParams.exposureStops);
    auto transform = OCIO::DisplayViewTransform::Create();
    transform->setSrc(OCIO::ROLE_SCENE_LINEAR);
    transform->setDisplay("sRGB");
    transform->setView(view);
    auto cpu = cfg->getProcessor(transform)->getDefaultCPUProcessor();
    OCIO::PackedImageDesc desc(want.pixels.data(), want.width, want.height, 3);
    cpu->apply(desc);
    for (float& v : want.pixels) v = std::clamp(v, 0.0f, 1.0f);  // what an 8-bit target holds
    const auto d = compareImages(got, want, 1.0 / 255);
    SCOPED_TRACE(view);
    // 1/255: the 8-bit output's rounding (half a code) plus OCIO's GPU/CPU differences.
    EXPECT_IMAGES_CLOSE(d, 1.0 / 255, 0.0, 1.0 / 255);
  }
  // The Standard view is the clamp-and-sRGB of the built-in linear operator: the two agree.
  renderer().setOcioView({config, "sRGB", "Standard"});
  RenderSettings s = plainSettings();
  s.camera.fovYDegrees = 80;
  s.useOcio = true;
  const Image viaOcio = renderer().renderToImage(s, w, h, OutputKind::Display);
  s.useOcio = false;
  const Image builtIn = renderer().renderToImage(s, w, h, OutputKind::Display);
  // One 8-bit code where the two round a value that lies on a half code differently.
  EXPECT_LE(compareImages(viaOcio, builtIn, 1.0 / 255).worst, 1.0 / 255 + 1e-6);
}

TEST_F(GlTest, ABadOcioConfigIsOneClearError) {
  try {
    renderer().setOcioView({"/nonexistent/config.ocio", "", ""});
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/config.ocio"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace probe::test

namespace probe::test {
namespace {

TEST_F(GlTest, ClosedMeshesAreCulledToTheSameImageAndOpenOnesShowTheirInside) {
  renderer().setEnvironment(makeCube(128, smoothSky));
  RenderSettings s = plainSettings();
  s.showMesh = true;
  s.material = display::Material::Reflect;
  const int w = 96, h = 96;
  preview::MeshData sphere = preview::makeSphere(64, 32);
  ASSERT_TRUE(sphere.closed);
  renderer().setMesh(sphere);
  const Image culled = renderer().renderToImage(s, w, h, OutputKind::Linear);
  sphere.closed = false;
  renderer().setMesh(sphere);
  const Image twoSided = renderer().renderToImage(s, w, h, OutputKind::Linear);
  // Culling a closed mesh's back faces changes nothing but a few silhouette pixels, where drawn
  // two-sided a back face's fragment wins against the front face's edge (0.04 % of the values
  // here; with culling the front face's sky reflection is there, as the CPU ray tracer has it).
  const auto same = compareImages(culled, twoSided, 0.0);
  EXPECT_LE(static_cast<double>(same.over), 2e-3 * static_cast<double>(same.compared))
      << same.describe();

  // A bowl: the half facing the camera (+Z) removed, so the camera looks at the inside, back faces
  // all. Open, so drawn two-sided: the centre shows the mesh, not the sky.
  preview::MeshData bowl = sphere;
  bowl.indices.clear();
  for (std::size_t t = 0; t < sphere.indices.size(); t += 3) {
    const float z = sphere.positions[sphere.indices[t]].z +
                    sphere.positions[sphere.indices[t + 1]].z +
                    sphere.positions[sphere.indices[t + 2]].z;
    if (z < 0)
      bowl.indices.insert(bowl.indices.end(), sphere.indices.begin() + t,
                          sphere.indices.begin() + t + 3);
  }
  bowl.closed = preview::isClosedAndOriented(bowl);
  EXPECT_FALSE(bowl.closed);
  RenderSettings skyOnly = s;
  skyOnly.showMesh = false;
  const Image sky = renderer().renderToImage(skyOnly, w, h, OutputKind::Linear);
  renderer().setMesh(bowl);
  const Image inside = renderer().renderToImage(s, w, h, OutputKind::Linear);
  bowl.closed = true;  // wrongly: its inside would be culled away
  renderer().setMesh(bowl);
  const Image wronglyCulled = renderer().renderToImage(s, w, h, OutputKind::Linear);
  double insideDiff = 0, culledDiff = 0;
  for (int c = 0; c < 3; ++c) {
    insideDiff += std::abs(inside.at(w / 2, h / 2, c) - sky.at(w / 2, h / 2, c));
    culledDiff += std::abs(wronglyCulled.at(w / 2, h / 2, c) - sky.at(w / 2, h / 2, c));
  }
  EXPECT_GT(insideDiff, 1e-3) << "the open bowl's inside is drawn";
  EXPECT_EQ(culledDiff, 0.0) << "and culling it would have shown the sky (the test can tell)";
}

}  // namespace
}  // namespace probe::test
