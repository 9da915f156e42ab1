// The previewer's pieces that need no GL: shader preprocessing and log rewriting, the controls,
// the orbit camera, the loader.
#define GLFW_INCLUDE_NONE  // key codes only; GL comes from epoxy
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "preview/camera.h"
#include "preview/controls.h"
#include "preview/gl/program.h"
#include "preview/loader.h"
#include "probe/core/error.h"

namespace probe::preview {
namespace {

TEST(ShaderLog, MesaAndNvidiaLinesNameTheFile) {
  const std::vector<std::string> files = {"composite.frag", "lib/tonemap.glsl"};
  EXPECT_EQ(gl::describeShaderLog("0:12(3): error: `x' undeclared\n", files),
            "composite.frag:12:3: error: `x' undeclared");
  EXPECT_EQ(gl::describeShaderLog("1(40) : error C1008: undefined variable \"y\"\n", files),
            "lib/tonemap.glsl:40: error C1008: undefined variable \"y\"");
  EXPECT_EQ(gl::describeShaderLog("0:1(1): error: a\n1:2(5): warning: b\n", files),
            "composite.frag:1:1: error: a; lib/tonemap.glsl:2:5: warning: b");
  EXPECT_EQ(gl::describeShaderLog("something else entirely\n", files), "something else entirely");
  EXPECT_EQ(gl::describeShaderLog("7:3(1): error: z\n", files), "source 7:3:1: error: z");
}

TEST(ShaderPreprocess, IncludesOnceWithLineDirectives) {
  gl::ProgramSources s;
  s.resolver = [](const std::string& path) -> std::optional<std::string> {
    if (path == "main.frag")
      return "#version 330 core\n#include \"a.glsl\"\n#include \"a.glsl\"\nvoid main() {}\n";
    if (path == "a.glsl") return "float a() { return 1.0; }\n";
    return std::nullopt;
  };
  s.defines = {"PROBE_TEST 1"};
  std::vector<std::string> files;
  const std::string out = gl::preprocessShader("main.frag", s, files);
  EXPECT_EQ(
      out,
      "#version 330 core\n#define PROBE_TEST 1\n#line 2 0\n#line 1 1\nfloat a() { return 1.0; }\n"
      "#line 3 0\n#line 4 0\nvoid main() {}\n");
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[1], "a.glsl");
}

TEST(ShaderPreprocess, RecursionAndVersionInIncludesAreErrors) {
  gl::ProgramSources s;
  s.resolver = [](const std::string& path) -> std::optional<std::string> {
    if (path == "v.frag") return "#version 330 core\n#include \"v.glsl\"\n";
    if (path == "v.glsl") return "#version 330 core\n";
    return std::nullopt;
  };
  std::vector<std::string> files;
  EXPECT_THROW(gl::preprocessShader("v.frag", s, files), Error);
  EXPECT_THROW(gl::preprocessShader("none.frag", s, files), Error);
}

TEST(Controls, KeysStepValuesAndCtrlStepsBack) {
  Controls c(2, 3, RenderSettings{}, false);
  const float e0 = c.state().settings.toneMapParams.exposureStops;
  EXPECT_TRUE(c.pressKey(GLFW_KEY_E, 0));
  EXPECT_FLOAT_EQ(c.state().settings.toneMapParams.exposureStops, e0 + 0.25f);
  c.pressKey(GLFW_KEY_E, GLFW_MOD_CONTROL);
  c.pressKey(GLFW_KEY_E, GLFW_MOD_CONTROL);
  EXPECT_FLOAT_EQ(c.state().settings.toneMapParams.exposureStops, e0 - 0.25f);
  c.pressKey(GLFW_KEY_C, 0);
  c.pressKey(GLFW_KEY_C, 0);
  EXPECT_EQ(c.state().probeIndex, 0);  // wraps around the two probes
  c.pressKey(GLFW_KEY_M, 0);
  EXPECT_EQ(c.state().meshIndex, 1);
  c.pressKey(GLFW_KEY_H, 0);
  c.pressKey(GLFW_KEY_H, 0);
  EXPECT_EQ(c.state().settings.material, display::Material::Pbr);  // fresnel, dispersion, pbr
  for (int i = 0; i < 4; ++i) c.pressKey(GLFW_KEY_H, 0);
  EXPECT_EQ(c.state().settings.material, RenderSettings{}.material);  // six materials, full cycle
  const float r0 = c.state().settings.materialParams.roughness;
  c.pressKey(GLFW_KEY_G, 0);
  EXPECT_FLOAT_EQ(c.state().settings.materialParams.roughness, r0 + 0.05f);
  c.pressKey(GLFW_KEY_J, GLFW_MOD_CONTROL);
  EXPECT_FLOAT_EQ(c.state().settings.materialParams.metallic, 0.9f);
  EXPECT_FALSE(c.pressKey(GLFW_KEY_F7, 0)) << "OCIO is not available";
  c.pressKey(GLFW_KEY_F3, 0);
  EXPECT_EQ(c.state().settings.toneMap, display::ToneMap::Reinhard);
  for (int i = 0; i < 40; ++i) c.pressKey(GLFW_KEY_RIGHT, 0);
  EXPECT_FLOAT_EQ(c.state().settings.splitPosition, 1.0f);  // clamped
  c.pressKey(GLFW_KEY_SPACE, 0);
  EXPECT_FLOAT_EQ(c.state().settings.toneMapParams.exposureStops, e0);
  EXPECT_EQ(c.state().settings.toneMap, RenderSettings{}.toneMap);
  EXPECT_FALSE(c.pressKey(GLFW_KEY_0, 0)) << "0 is bound to nothing";
}

TEST(Controls, MouseOrbitsAndZooms) {
  Controls c(1, 1, RenderSettings{}, false);
  c.drag(GLFW_MOUSE_BUTTON_LEFT, 10, 1000);
  EXPECT_FLOAT_EQ(c.state().settings.camera.yawDegrees, -3.0f);
  EXPECT_FLOAT_EQ(c.state().settings.camera.pitchDegrees, 89.0f);  // clamped short of the pole
  const float d = c.state().settings.camera.distance;
  c.scroll(1);
  EXPECT_LT(c.state().settings.camera.distance, d);
  for (int i = 0; i < 200; ++i) c.scroll(1);
  EXPECT_GE(c.state().settings.camera.distance, 1.2f);  // never inside the object
}

TEST(OrbitCamera, LooksAtTheOriginAlongMinusZByDefault) {
  OrbitCamera cam;
  const glm::vec3 centre = cam.rayDirection(50, 50, 100, 100);
  EXPECT_NEAR(centre.z, -1.0f, 1e-6f);
  // The top-left pixel looks up and left; the ray matches the projection's inverse.
  const glm::vec3 corner = cam.rayDirection(0, 0, 200, 100);
  EXPECT_LT(corner.x, 0);
  EXPECT_GT(corner.y, 0);
  const glm::mat4 inv = glm::inverse(cam.projection(2.0f) * cam.view());
  glm::vec4 far = inv * glm::vec4(-1, 1, 1, 1), near = inv * glm::vec4(-1, 1, -1, 1);
  const glm::vec3 viaMatrix = glm::normalize(glm::vec3(far) / far.w - glm::vec3(near) / near.w);
  EXPECT_NEAR(glm::dot(viaMatrix, corner), 1.0f, 1e-5f);
  cam.yawDegrees = 90;
  EXPECT_NEAR(cam.eye().x, 3.0f, 1e-5f);  // positive yaw moves the camera towards +X
}

// The previewer's loader holds one worker however many jobs come (a long --watch session, files
// dropped one after another): the jobs run in order on one thread that is not the caller's, each
// result or error through its future, and the jobs still queued when it is destroyed run first.
TEST(Loader, OneWorkerRunsTheJobsInOrder) {
  std::atomic<int> finished{0};
  std::vector<std::future<int>> results;
  std::mutex mutex;
  std::set<std::thread::id> ids;
  std::vector<int> order;
  {
    Loader loader;
    EXPECT_EQ(loader.threadsStarted(), 0);
    for (int i = 0; i < 200; ++i)
      results.push_back(loader.submit([&, i] {
        {
          const std::lock_guard<std::mutex> lock(mutex);
          ids.insert(std::this_thread::get_id());
          order.push_back(i);
        }
        ++finished;
        if (i % 50 == 7) throw Error("job " + std::to_string(i) + " failed");
        return i * i;
      }));
    EXPECT_EQ(results[3].get(), 9);
    EXPECT_EQ(loader.threadsStarted(), 1);
  }
  EXPECT_EQ(finished.load(), 200) << "the queued jobs run before the loader is gone";
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_NE(*ids.begin(), std::this_thread::get_id());
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
    if (i % 50 == 7) {
      EXPECT_THROW(results[static_cast<std::size_t>(i)].get(), Error) << i;
    } else if (i != 3) {
      EXPECT_EQ(results[static_cast<std::size_t>(i)].get(), i * i);
    }
  }
}

}  // namespace
}  // namespace probe::preview
