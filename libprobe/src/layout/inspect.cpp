#include "probe/layout/inspect.h"

#include "probe/layout/cubemap.h"

namespace probe {
namespace {

// Code values as 0..1 floats: what layout detection reads, whatever the bit depth.
Image toNormalisedFloat(const CodeImage& codes) {
  Image image(codes.width, codes.height, codes.channels);
  image.channelNames = codes.channelNames;
  const float scale = 1.0f / codes.maxCode();
  for (std::size_t i = 0; i < codes.sampleCount(); ++i) image.pixels[i] = codes.code(i) * scale;
  return image;
}

}  // namespace

ProbeFileInfo inspectFile(const std::string& file, const ReadLimits& limits) {
  ProbeFileInfo info;
  if (isKtx2File(file) && readKtx2Header(file, limits).table) {
    // An RG table (probe dfg): statistics over its values as R, G, 0.
    Ktx2Header header;
    const Image table = readKtx2Table(file, limits, &header);
    Image rgb(table.width, table.height, 3);
    for (std::size_t i = 0; i < table.pixelCount(); ++i)
      rgb.pixels[i * 3] = table.pixels[i * 2], rgb.pixels[i * 3 + 1] = table.pixels[i * 2 + 1];
    info.ktx2 = header;
    ImageHeader& h = info.header;
    h.format = "ktx2";
    h.width = header.faceSize;
    h.height = header.height;
    h.channels = 2;
    h.channelNames = {"R", "G"};
    h.pixelType = header.float32 ? PixelType::Float : PixelType::Half;
    info.hdr = true;
    info.invalid = countInvalidPixels(rgb);
    info.luminance = luminanceStats(rgb);
    info.luminanceOver = "the table's R and G read as colour";
    info.layout.reason = "2-D RG table, one level";
    for (const auto& [key, value] : header.keyValues)
      if (key == "probe.dfg") info.layout.reason += "; split-sum DFG table (probe dfg): " + value;
    return info;
  }
  if (isKtx2File(file)) {
    // A KTX2 cube map: statistics over its six faces side by side.
    Ktx2Header header;
    const Image strip = packCubeLayout(readKtx2(file, limits, &header), Layout::HStrip);
    info.ktx2 = header;
    ImageHeader& h = info.header;
    h.format = "ktx2";
    h.width = h.height = info.ktx2->faceSize;
    h.channels = 4;
    h.channelNames = {"R", "G", "B", "A"};
    h.pixelType = info.ktx2->float32 ? PixelType::Float : PixelType::Half;
    info.hdr = true;
    info.invalid = countInvalidPixels(strip);
    info.luminance = luminanceStats(strip);
    info.luminanceOver = "all six faces";
    info.layout.layout = Layout::HStrip;
    info.layout.candidates = {Layout::HStrip};
    const int levels = info.ktx2->levels;
    info.layout.reason = std::to_string(levels) + " mip level" + (levels == 1 ? "" : "s");
    for (const auto& [key, value] : info.ktx2->keyValues) {
      if (key == "probe.roughness")
        info.layout.reason += ", GGX prefiltered (probe prefilter): roughness per level " + value;
      if (key == "probe.irradiance")
        info.layout.reason += ", diffuse irradiance E(n) / pi (probe prefilter --irradiance)";
    }
    for (const auto& [key, value] : info.ktx2->keyValues)
      if (key == "probe.sh")
        info.layout.reason +=
            "; spherical harmonics of the radiance and irradiance in key probe.sh";
    return info;
  }
  info.header = readImageHeader(file, limits);
  const PixelType type = info.header.pixelType;
  if (type == PixelType::UInt8 || type == PixelType::UInt16) {
    const CodeImage codes = readCodeImage(file, limits);
    info.codes = codeStats(codes);
    info.codeBits = codes.bitsPerSample;
    info.layout = detectLayout(toNormalisedFloat(codes));
    return info;
  }
  const Image image = readImage(file, limits);
  info.hdr = true;
  info.layout = detectLayout(image);
  info.invalid = countInvalidPixels(image);
  if (info.layout.layout && *info.layout.layout != Layout::LatLong &&
      *info.layout.layout != Layout::Cube && *info.layout.layout != Layout::HStrip) {
    const auto mask = coverageMask(*info.layout.layout, image.width, image.height);
    info.luminance = luminanceStats(image, &mask);
    info.luminanceOver =
        std::string("the ") + std::string(layoutName(*info.layout.layout)) + "'s covered area";
  } else {
    info.luminance = luminanceStats(image);
    info.luminanceOver = "all pixels";
  }
  return info;
}

}  // namespace probe
