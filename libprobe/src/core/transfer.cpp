#include "probe/core/transfer.h"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cassert>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/core/response_curve.h"

namespace OCIO = OCIO_NAMESPACE;

namespace probe {
namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string shortNumber(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

constexpr const char* kValidForms =
    "use srgb, linear, gamma:G (G from 0.1 to 10) or a response FILE.csv";

// The analytic curve through OpenColorIO, at values `in` (0..1), in place. sRGB is IEC 61966-2-1's
// piecewise curve (OCIO's ExponentWithLinearTransform, gamma 2.4 and offset 0.055, whose forward
// direction decodes); gamma:G is an ExponentTransform (forward: in^G).
void evaluateDecode(const TransferSpec& spec, std::vector<float>& values) {
  OCIO::TransformRcPtr transform;
  if (spec.kind == TransferSpec::Kind::Srgb) {
    auto t = OCIO::ExponentWithLinearTransform::Create();
    const double gamma[4] = {2.4, 2.4, 2.4, 1.0};
    const double offset[4] = {0.055, 0.055, 0.055, 0.0};
    t->setGamma(gamma);
    t->setOffset(offset);
    transform = t;
  } else if (spec.kind == TransferSpec::Kind::Gamma) {
    auto t = OCIO::ExponentTransform::Create();
    const double value[4] = {spec.gamma, spec.gamma, spec.gamma, 1.0};
    t->setValue(value);
    transform = t;
  } else {
    return;  // linear: the identity
  }
  try {
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateRaw();
    const OCIO::ConstProcessorRcPtr processor = config->getProcessor(transform);
    // No approximations (OCIO's fast pow would cost the exact round trip of codes).
    const OCIO::ConstCPUProcessorRcPtr cpu = processor->getOptimizedCPUProcessor(
        OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, OCIO::OPTIMIZATION_NONE);
    // One channel of values as a 1-pixel-high grey image, applied as R of RGB triples.
    std::vector<float> rgb(values.size() * 3);
    for (std::size_t i = 0; i < values.size(); ++i)
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = values[i];
    OCIO::PackedImageDesc desc(rgb.data(), static_cast<long>(values.size()), 1, 3);
    cpu->apply(desc);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = rgb[3 * i];
  } catch (const OCIO::Exception& e) {
    throw Error("OpenColorIO cannot evaluate " + spec.describe() + ": " + e.what());
  }
}

}  // namespace

std::string TransferSpec::describe() const {
  switch (kind) {
    case Kind::Srgb:
      return "sRGB";
    case Kind::Linear:
      return "linear";
    case Kind::Gamma:
      return "gamma " + shortNumber(gamma);
    case Kind::Response:
      return "response " + response.string();
  }
  return {};
}

TransferSpec parseTransferSpec(std::string_view text) {
  const std::string quoted = "'" + std::string(text) + "'";
  const std::string name = lower(text);
  TransferSpec spec;
  if (name == "srgb") return spec;
  if (name == "linear") {
    spec.kind = TransferSpec::Kind::Linear;
    return spec;
  }
  if (name.starts_with("gamma:")) {
    const std::string_view number = text.substr(6);
    double g = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), g);
    if (number.empty() || ec != std::errc() || end != number.data() + number.size() ||
        !std::isfinite(g))
      throw Error(quoted + ": gamma:G needs a number G (e.g. gamma:2.2)");
    if (!(g >= kMinTransferGamma && g <= kMaxTransferGamma))
      throw Error(quoted + ": the gamma must be from 0.1 to 10");
    spec.kind = TransferSpec::Kind::Gamma;
    spec.gamma = g;
    return spec;
  }
  if (name.size() > 4 && name.ends_with(".csv")) {
    spec.kind = TransferSpec::Kind::Response;
    spec.response = std::filesystem::path(std::string(text));
    return spec;
  }
  throw Error(quoted + ": " + kValidForms);
}

TransferSpec defaultTransfer(const ImageHeader& header, std::string* reason) {
  TransferSpec spec;
  const std::optional<std::string> space = header.attributes.string("oiio:ColorSpace");
  const std::string name = space ? lower(*space) : std::string();
  auto says = [&](const std::string& what) {
    if (reason) *reason = "the file says " + *space + ": " + what;
  };
  // OpenImageIO says "Linear" (or "linear"); OCIO configs name such spaces "scene_linear",
  // "lin_srgb", "lin_rec709", "Linear Rec.709 (sRGB)", ...
  if (name.find("linear") != std::string::npos || name.starts_with("lin_") || name == "raw") {
    spec.kind = TransferSpec::Kind::Linear;
    says("linear");
    return spec;
  }
  if (name.starts_with("gamma")) {
    double g = 0;
    const char* first = name.data() + 5;
    const auto [end, ec] = std::from_chars(first, name.data() + name.size(), g);
    if (ec == std::errc() && end == name.data() + name.size() && g >= kMinTransferGamma &&
        g <= kMaxTransferGamma) {
      if (std::abs(g - 1.0) < 1e-3) {
        spec.kind = TransferSpec::Kind::Linear;
        says("linear");
      } else {
        spec.kind = TransferSpec::Kind::Gamma;
        spec.gamma = g;
        says("gamma " + shortNumber(g));
      }
      return spec;
    }
  }
  if (reason) *reason = "the default for integer files";
  return spec;
}

TransferCurve::TransferCurve(const TransferSpec& spec, int maxCode, int channels)
    : spec_(spec), maxCode_(maxCode) {
  assert(maxCode == 255 || maxCode == 65535);
  assert(channels >= 1);
  const std::size_t codes = static_cast<std::size_t>(maxCode) + 1;
  if (spec.kind == TransferSpec::Kind::Response) {
    const ResponseCurve response = loadResponseCsv(spec.response);
    if (response.codes() != static_cast<int>(codes))
      throw Error(spec.response, "is a response for " + std::to_string(response.bits) +
                                     "-bit codes, and the image has " +
                                     std::to_string(maxCode == 255 ? 8 : 16) + "-bit codes");
    if (response.channels() != 1 && response.channels() < channels)
      throw Error(spec.response, "has " + std::to_string(response.channels()) +
                                     " channels, and the image has " + std::to_string(channels) +
                                     " colour channels");
    // Relative exposure exp(g), each channel normalised so that its top code is 1 (the gauge of g
    // is one constant per channel anyway: a saturated white decodes to white).
    for (int c = 0; c < response.channels(); ++c) {
      const double top = response.g(c, maxCode);
      std::vector<float>& d = decode_.emplace_back(codes);
      std::vector<float>& b = boundaries_.emplace_back(codes - 1);
      for (std::size_t z = 0; z < codes; ++z)
        d[z] = static_cast<float>(std::exp(response.g(c, static_cast<int>(z)) - top));
      for (std::size_t z = 0; z + 1 < codes; ++z)
        b[z] = static_cast<float>(std::exp(
            0.5 * (response.g(c, static_cast<int>(z)) + response.g(c, static_cast<int>(z) + 1)) -
            top));
    }
    return;
  }
  // Codes and the midpoints between them in one pass: values k / (2 maxCode), even k codes.
  std::vector<float> values(2 * codes - 1);
  for (std::size_t k = 0; k < values.size(); ++k)
    values[k] = static_cast<float>(static_cast<double>(k) / (2.0 * maxCode));
  evaluateDecode(spec, values);
  std::vector<float>& d = decode_.emplace_back(codes);
  std::vector<float>& b = boundaries_.emplace_back(codes - 1);
  for (std::size_t z = 0; z < codes; ++z) d[z] = values[2 * z];
  for (std::size_t z = 0; z + 1 < codes; ++z) b[z] = values[2 * z + 1];
  d.front() = 0.0f;  // exact ends, whatever the library's rounding
  d.back() = 1.0f;
}

int TransferCurve::encode(int channel, float linear) const noexcept {
  const std::vector<float>& b = curve(boundaries_, channel);
  if (!(linear > 0.0f)) return 0;  // also NaN
  // The first boundary at or above the value: its code (flat stretches of a response go to their
  // lowest code).
  return static_cast<int>(std::lower_bound(b.begin(), b.end(), linear) - b.begin());
}

void TransferCurve::decodeImage(Image& image, int alphaChannel) const {
  const int n = image.channels;
  const float scale = static_cast<float>(maxCode_);
  float* p = image.pixels.data();
  const std::size_t pixels = image.pixelCount();
  for (int c = 0; c < n; ++c) {
    if (c == alphaChannel) continue;
    const std::vector<float>& d = curve(decode_, c);
    for (std::size_t i = 0; i < pixels; ++i) {
      float& v = p[i * n + c];
      // readImage gives code / maxCode: the code back by rounding (exact for 8 and 16 bits).
      const float code = std::clamp(std::nearbyint(v * scale), 0.0f, scale);
      v = d[static_cast<std::size_t>(code)];
    }
  }
}

std::string InputTransfer::describe(std::string_view option) const {
  if (!decoded)
    return requested ? "float data, not decoded (" + std::string(option) + " is for integer files)"
                     : "float data, not decoded";
  std::string out = std::to_string(bits) + "-bit codes decoded as " + spec.describe() + " (";
  out += requested ? "given" : reason + "; " + std::string(option) + " overrides";
  return out + ")";
}

InputTransfer decodeInputTransfer(Image& image, const ImageHeader& header,
                                  const std::optional<TransferSpec>& requested) {
  InputTransfer done;
  done.requested = requested.has_value();
  if (header.isHdr()) return done;
  done.decoded = true;
  done.bits = header.pixelType == PixelType::UInt8 ? 8 : 16;
  done.spec = requested ? *requested : defaultTransfer(header, &done.reason);
  const int alpha = header.alphaChannel;
  const int colour = image.channels - (alpha >= 0 && alpha < image.channels ? 1 : 0);
  const TransferCurve curve(done.spec, done.bits == 8 ? 255 : 65535, std::max(colour, 1));
  curve.decodeImage(image, alpha);
  image.attributes.erase("oiio:ColorSpace");
  return done;
}

}  // namespace probe
