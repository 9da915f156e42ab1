// The scene: the mesh (or the two reference balls) with its environment material, then the skybox
// behind it, into an RGBA16F target with depth; on the HDR side the shaders also write bloom's
// bright pass into a second target (lib/bright_output.glsl). The split screen's LDR side is drawn
// from the 8-bit probe into an RGBA8 target of its own.
#pragma once

#include <map>

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/passes/frame.h"
#include "preview/passes/gpu_scene.h"

namespace probe::preview {

class ScenePass {
 public:
  ScenePass();  // compiles the skybox and the default material's program
  void resize(int width, int height, bool split);

  struct Times {
    double mesh = 0, skybox = 0;
  };
  // Columns [x0, x1) of one side: the HDR probe into hdr() (with the bright pass into bright()
  // when brightOutput), or on the LDR side the 8-bit probe into ldr(). Throws when the material
  // needs lighting that `scene` lacks. Adds the side's milliseconds to `times`.
  void run(const Frame& frame, const GpuScene& scene, bool ldrSide, int x0, int x1,
           bool brightOutput, Times& times);

  const gl::RenderTarget& hdr() const { return hdr_; }  // colour and depth
  const gl::RenderTarget& ldr() const { return ldr_; }
  const gl::RenderTarget& bright() const { return bright_; }

 private:
  const gl::Program& meshProgram(display::Material m, bool brightOutput);
  void ensureDfg();
  void drawMesh(const Frame& frame, const GpuScene& scene, bool ldrSide, bool brightOutput,
                GLuint cube);
  void drawSky(const Frame& frame, bool brightOutput, GLuint cube);

  gl::Program skybox_, skyboxBright_;  // skyboxBright_ compiled on first use
  // Per material and bright output, compiled on first use.
  std::map<int, gl::Program> meshVariants_;
  gl::Texture dfg_;   // the DFG table the pbr materials read, made on first use
  MeshBuffers ball_;  // the reference balls' sphere, made on first use
  gl::RenderTarget hdr_, ldr_, bright_;
  // hdr_'s colour and depth with bright_ as a second attachment.
  gl::Framebuffer hdrAndBright_;
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
