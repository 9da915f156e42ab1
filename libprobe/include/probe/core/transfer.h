// Transfer functions of integer image codes: how an 8- or 16-bit file's codes map to relative
// linear light, so that a photo read into a float (scene-linear) result is decoded first, and an
// LDR output is encoded back through the same curve (a code read and written unresampled comes
// back unchanged).
//
// The analytic curves (sRGB, gamma) are evaluated by OpenColorIO, once per code, into a lookup
// table; a response saved by `probe assemble --save-response` is read by loadResponseCsv.
// Float files (EXR, HDR, float TIFF) are never decoded.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "probe/core/image.h"

namespace probe {

struct ImageHeader;

struct TransferSpec {
  enum class Kind { Srgb, Linear, Gamma, Response };
  Kind kind = Kind::Srgb;
  double gamma = 1.0;              // Gamma: linear = code^gamma (code in 0..1)
  std::filesystem::path response;  // Response: the CSV file

  // "sRGB", "linear", "gamma 2.2", "response r.csv".
  std::string describe() const;
};

// Exponents gamma:G accepts (outside them no camera or display encodes).
inline constexpr double kMinTransferGamma = 0.1;
inline constexpr double kMaxTransferGamma = 10.0;

// "srgb", "linear", "gamma:G" (kMinTransferGamma <= G <= kMaxTransferGamma) or a path ending in
// ".csv" (not opened here). Throws probe::Error naming the text and the valid forms.
TransferSpec parseTransferSpec(std::string_view text);

// What a file's metadata says about its transfer (OpenImageIO's oiio:ColorSpace, set from PNG's
// sRGB/gAMA chunks and similar): Linear for a linear colour space or a gamma of 1, Gamma for
// "GammaG", Srgb otherwise (the usual encoding of PNG/JPEG/TIFF from cameras and editors).
// `reason` says which.
TransferSpec defaultTransfer(const ImageHeader& header, std::string* reason = nullptr);

// A transfer evaluated for every code of one bit depth, per channel (one curve shared by all
// channels, except a response file with a curve per channel).
class TransferCurve {
 public:
  // maxCode: 255 or 65535. Throws probe::Error for a response file that cannot be read, or whose
  // codes or channels do not fit (`channels`: the colour channels it will be applied to).
  TransferCurve(const TransferSpec& spec, int maxCode, int channels);

  const TransferSpec& spec() const noexcept { return spec_; }
  int maxCode() const noexcept { return maxCode_; }

  // Relative linear light of a code (top code 1).
  float decode(int channel, int code) const noexcept { return curve(decode_, channel)[code]; }
  // The nearest code (rounding in the encoded domain for sRGB and gamma, halfway in log exposure
  // for a response): encode(decode(c)) == c for every code.
  int encode(int channel, float linear) const noexcept;

  // Decodes an image read by readImage (integer codes as code / maxCode) in place: every channel
  // but `alphaChannel` (-1: none).
  void decodeImage(Image& image, int alphaChannel) const;

 private:
  const std::vector<float>& curve(const std::vector<std::vector<float>>& c,
                                  int channel) const noexcept {
    return c[c.size() == 1 ? 0 : static_cast<std::size_t>(channel) % c.size()];
  }

  TransferSpec spec_;
  int maxCode_ = 255;
  std::vector<std::vector<float>> decode_;  // [channel or 0][code]
  // [channel or 0][c]: the linear value between codes c and c + 1 (maxCode entries).
  std::vector<std::vector<float>> boundaries_;
};

// What was done to an image read from a file (decodeInputTransfer).
struct InputTransfer {
  bool decoded = false;    // false: a float file, left as stored
  int bits = 0;            // 8 or 16 (the codes' depth; deeper integers are decoded at 16)
  TransferSpec spec;       // the curve used, when decoded
  bool requested = false;  // spec came from the caller, not from defaultTransfer
  std::string reason;      // why that curve: "the default for integer files", "the file says ..."

  // One line for a command's report, e.g. "8-bit codes decoded as sRGB (the default for integer
  // files; --input-transfer overrides)", "float data, not decoded".
  std::string describe(std::string_view option = "--input-transfer") const;
};

// Decodes an image that readImage read with `header` into relative linear light: integer codes
// through `requested` (nothing: defaultTransfer), float data left alone. The file's
// oiio:ColorSpace attribute is dropped from a decoded image (it described the codes). Throws
// probe::Error for a response file that cannot be used.
InputTransfer decodeInputTransfer(Image& image, const ImageHeader& header,
                                  const std::optional<TransferSpec>& requested);

}  // namespace probe
