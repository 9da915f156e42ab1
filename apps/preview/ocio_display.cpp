#include "preview/ocio_display.h"

#include <OpenColorIO/OpenColorIO.h>

#include <filesystem>

#include "preview/renderer.h"
#include "probe/core/error.h"

namespace OCIO = OCIO_NAMESPACE;

namespace probe::preview {

struct OcioDisplay::State {
  std::string shaderText;
  std::string description;
  OCIO::GpuShaderDescRcPtr desc;
  struct Lut {
    std::string sampler;
    GLenum target = GL_TEXTURE_2D;
    gl::Texture texture;
  };
  std::vector<Lut> luts;
};

OcioDisplay::OcioDisplay(const OcioView& view) : s_(std::make_unique<State>()) {
  const std::filesystem::path file = view.config;
  if (!std::filesystem::exists(file)) throw Error(file, "no such OpenColorIO config");
  try {
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(view.config.c_str());
    const std::string display = view.display.empty() ? config->getDefaultDisplay() : view.display;
    if (display.empty()) throw Error(file, "the config has no display");
    bool known = false;
    std::string displays;
    for (int i = 0; i < config->getNumDisplays(); ++i) {
      known = known || display == config->getDisplay(i);
      displays += std::string(i ? ", " : "") + config->getDisplay(i);
    }
    if (!known) throw Error(file, "no display '" + display + "' (it has: " + displays + ")");
    const std::string viewName =
        view.view.empty() ? config->getDefaultView(display.c_str()) : view.view;
    bool knownView = false;
    std::string views;
    for (int i = 0; i < config->getNumViews(display.c_str()); ++i) {
      knownView = knownView || viewName == config->getView(display.c_str(), i);
      views += std::string(i ? ", " : "") + config->getView(display.c_str(), i);
    }
    if (!knownView)
      throw Error(
          file, "display '" + display + "' has no view '" + viewName + "' (it has: " + views + ")");

    OCIO::DisplayViewTransformRcPtr transform = OCIO::DisplayViewTransform::Create();
    transform->setSrc(OCIO::ROLE_SCENE_LINEAR);
    transform->setDisplay(display.c_str());
    transform->setView(viewName.c_str());
    OCIO::ConstProcessorRcPtr processor = config->getProcessor(transform);
    OCIO::ConstGPUProcessorRcPtr gpu = processor->getDefaultGPUProcessor();
    s_->desc = OCIO::GpuShaderDesc::CreateShaderDesc();
    s_->desc->setLanguage(OCIO::GPU_LANGUAGE_GLSL_4_0);
    s_->desc->setFunctionName("OCIODisplay");
    s_->desc->setResourcePrefix("ocio_");
    gpu->extractGpuShaderInfo(s_->desc);
    s_->shaderText = s_->desc->getShaderText();
    s_->description = file.filename().string() + ": " + display + " / " + viewName;
  } catch (const OCIO::Exception& e) {
    throw Error(file, std::string("OpenColorIO: ") + singleLine(e.what()));
  }

  for (unsigned i = 0; i < s_->desc->getNum3DTextures(); ++i) {
    const char *textureName = nullptr, *sampler = nullptr;
    unsigned edge = 0;
    OCIO::Interpolation interpolation = OCIO::INTERP_LINEAR;
    s_->desc->get3DTexture(i, textureName, sampler, edge, interpolation);
    const float* values = nullptr;
    s_->desc->get3DTextureValues(i, values);
    State::Lut lut{sampler, GL_TEXTURE_3D, gl::makeTexture()};
    glBindTexture(GL_TEXTURE_3D, lut.texture.get());
    const GLint filter = interpolation == OCIO::INTERP_NEAREST ? GL_NEAREST : GL_LINEAR;
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, filter);
    for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
      glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
    const GLsizei n = static_cast<GLsizei>(edge);
    glTexImage3D(GL_TEXTURE_3D, 0, GL_RGB32F, n, n, n, 0, GL_RGB, GL_FLOAT, values);
    s_->luts.push_back(std::move(lut));
  }
  for (unsigned i = 0; i < s_->desc->getNumTextures(); ++i) {
    const char *textureName = nullptr, *sampler = nullptr;
    unsigned width = 0, height = 0;
    OCIO::GpuShaderDesc::TextureType channel = OCIO::GpuShaderDesc::TEXTURE_RGB_CHANNEL;
    OCIO::Interpolation interpolation = OCIO::INTERP_LINEAR;
    s_->desc->getTexture(i, textureName, sampler, width, height, channel, interpolation);
    const float* values = nullptr;
    s_->desc->getTextureValues(i, values);
    // OCIO's GLSL samples 1D LUTs as sampler2D when height > 1 and as sampler1D otherwise.
    const GLenum target = height > 1 ? GL_TEXTURE_2D : GL_TEXTURE_1D;
    State::Lut lut{sampler, target, gl::makeTexture()};
    glBindTexture(target, lut.texture.get());
    const GLint filter = interpolation == OCIO::INTERP_NEAREST ? GL_NEAREST : GL_LINEAR;
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, filter);
    glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    const bool red = channel == OCIO::GpuShaderDesc::TEXTURE_RED_CHANNEL;
    const GLint internal = red ? GL_R32F : GL_RGB32F;
    const GLenum format = red ? GL_RED : GL_RGB;
    if (target == GL_TEXTURE_2D)
      glTexImage2D(target, 0, internal, static_cast<GLsizei>(width), static_cast<GLsizei>(height),
                   0, format, GL_FLOAT, values);
    else
      glTexImage1D(target, 0, internal, static_cast<GLsizei>(width), 0, format, GL_FLOAT, values);
    s_->luts.push_back(std::move(lut));
  }
  gl::checkError("uploading OpenColorIO's LUTs");
}

OcioDisplay::~OcioDisplay() = default;
OcioDisplay::OcioDisplay(OcioDisplay&&) noexcept = default;
OcioDisplay& OcioDisplay::operator=(OcioDisplay&&) noexcept = default;

const std::string& OcioDisplay::shaderText() const { return s_->shaderText; }
const std::string& OcioDisplay::description() const { return s_->description; }

void OcioDisplay::bind(const gl::Program& program, int firstUnit) const {
  int unit = firstUnit;
  for (const State::Lut& lut : s_->luts) {
    glActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + unit));
    glBindTexture(lut.target, lut.texture.get());
    program.set(lut.sampler, unit);
    ++unit;
  }
  glActiveTexture(GL_TEXTURE0);
  for (unsigned i = 0; i < s_->desc->getNumUniforms(); ++i) {
    OCIO::GpuShaderDesc::UniformData data;
    const std::string name = s_->desc->getUniform(i, data);
    if (!program.has(name)) continue;
    const GLint loc = program.location(name);
    switch (data.m_type) {
      case OCIO::UNIFORM_DOUBLE:
        glUniform1f(loc, static_cast<float>(data.m_getDouble()));
        break;
      case OCIO::UNIFORM_BOOL:
        glUniform1i(loc, data.m_getBool() ? 1 : 0);
        break;
      case OCIO::UNIFORM_FLOAT3: {
        const OCIO::Float3& v = data.m_getFloat3();
        glUniform3f(loc, v[0], v[1], v[2]);
        break;
      }
      case OCIO::UNIFORM_VECTOR_FLOAT:
        glUniform1fv(loc, data.m_vectorFloat.m_getSize(), data.m_vectorFloat.m_getVector());
        break;
      case OCIO::UNIFORM_VECTOR_INT:
        glUniform1iv(loc, data.m_vectorInt.m_getSize(), data.m_vectorInt.m_getVector());
        break;
      default:
        break;
    }
  }
}

}  // namespace probe::preview
