// The probe_oiio module: OpenImageIO's ImageInput and ImageOutput behind the interface in
// core/oiio_module.h. Nothing here calls into libprobe (it is not linked in); every exception
// stops here.
#include <OpenImageIO/imageio.h>

#include <limits>
#include <mutex>
#include <utility>

#include "../core/oiio_module.h"

namespace probe::detail::oiio {
namespace {

PixelType fromTypeDesc(OIIO::TypeDesc type) {
  switch (type.basetype) {
    case OIIO::TypeDesc::UINT8:
      return PixelType::UInt8;
    case OIIO::TypeDesc::UINT16:
      return PixelType::UInt16;
    case OIIO::TypeDesc::UINT32:
      return PixelType::UInt32;
    case OIIO::TypeDesc::HALF:
      return PixelType::Half;
    case OIIO::TypeDesc::FLOAT:
      return PixelType::Float;
    case OIIO::TypeDesc::DOUBLE:
      return PixelType::Double;
    default:
      return PixelType::Other;
  }
}

OIIO::TypeDesc toTypeDesc(PixelType type) {
  switch (type) {
    case PixelType::UInt8:
      return OIIO::TypeDesc::UINT8;
    case PixelType::UInt16:
      return OIIO::TypeDesc::UINT16;
    case PixelType::UInt32:
      return OIIO::TypeDesc::UINT32;
    case PixelType::Half:
      return OIIO::TypeDesc::HALF;
    case PixelType::Float:
      return OIIO::TypeDesc::FLOAT;
    case PixelType::Double:
      return OIIO::TypeDesc::DOUBLE;
    case PixelType::Other:
      break;
  }
  return OIIO::TypeDesc::UNKNOWN;
}

// Scalar int, float and string attributes, as probe carries them; arrays, matrices and
// timecodes are left out.
std::vector<Attribute> scalarAttributes(const OIIO::ImageSpec& spec) {
  std::vector<Attribute> attributes;
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    const OIIO::TypeDesc t = p.type();
    if (p.nvalues() != 1 || t.aggregate != OIIO::TypeDesc::SCALAR || t.arraylen != 0) continue;
    switch (t.basetype) {
      case OIIO::TypeDesc::INT8:
      case OIIO::TypeDesc::UINT8:
      case OIIO::TypeDesc::INT16:
      case OIIO::TypeDesc::UINT16:
      case OIIO::TypeDesc::INT32:
        attributes.push_back({p.name().string(), p.get_int()});
        break;
      case OIIO::TypeDesc::UINT32: {
        const unsigned v = p.get<unsigned>();
        if (v <= static_cast<unsigned>(std::numeric_limits<int>::max()))
          attributes.push_back({p.name().string(), static_cast<int>(v)});
        break;
      }
      case OIIO::TypeDesc::HALF:
      case OIIO::TypeDesc::FLOAT:
      case OIIO::TypeDesc::DOUBLE:
        attributes.push_back({p.name().string(), p.get_float()});
        break;
      case OIIO::TypeDesc::STRING:
        attributes.push_back({p.name().string(), p.get_string()});
        break;
      default:
        break;
    }
  }
  return attributes;
}

template <typename IO>
std::string errorOf(IO* io) {
  std::string message = io ? io->geterror() : std::string();
  const std::string global = OIIO::geterror();
  return message.empty() ? global : message;
}

class OiioInput final : public Input {
 public:
  explicit OiioInput(std::unique_ptr<OIIO::ImageInput> input) : input_(std::move(input)) {
    const OIIO::ImageSpec& s = input_->spec();
    spec_.format = input_->format_name();
    spec_.x = s.x;
    spec_.y = s.y;
    spec_.z = s.z;
    spec_.width = s.width;
    spec_.height = s.height;
    spec_.depth = s.depth;
    spec_.channels = s.nchannels;
    spec_.channelNames = s.channelnames;
    spec_.alphaChannel = s.alpha_channel;
    OIIO::TypeDesc type = s.format;
    for (const auto& f : s.channelformats)
      if (f.size() > type.size()) type = f;
    spec_.pixelType = fromTypeDesc(type);
    spec_.bitsPerSample =
        s.get_int_attribute("oiio:BitsPerSample", static_cast<int>(type.size() * 8));
    spec_.subimages = s.get_int_attribute("oiio:subimages", 1);
    spec_.tileWidth = s.tile_width;
    spec_.tileHeight = s.tile_height;
    spec_.deep = s.deep;
    spec_.attributes = scalarAttributes(s);
  }

  const Spec& spec() const override { return spec_; }

  bool readRows(int y0, int y1, PixelType type, void* out) override {
    try {
      const OIIO::ImageSpec& s = input_->spec();
      const OIIO::TypeDesc t = toTypeDesc(type);
      bool ok = true;
      if (s.tile_width == 0) {
        // Line by line, straight into place: for PNG 1.4x faster than read_image, which decodes
        // into a buffer of its own first (docs/benchmarks.md).
        const std::size_t line = static_cast<std::size_t>(s.width) * s.nchannels * t.size();
        auto* bytes = static_cast<char*>(out);
        for (int y = y0; y < y1 && ok; ++y)
          ok = input_->read_scanline(s.y + y, s.z, t,
                                     bytes + static_cast<std::size_t>(y - y0) * line);
      } else {
        ok = input_->read_tiles(0, 0, s.x, s.x + s.width, s.y + y0, s.y + y1, s.z,
                                s.z + std::max(1, s.depth), 0, s.nchannels, t, out);
      }
      // Some decoders report a short read as an error while still returning true.
      return ok && !input_->has_error();
    } catch (const std::exception& e) {
      exception_ = e.what();
      return false;
    }
  }

  std::string error() override {
    std::string message = errorOf(input_.get());
    if (message.empty()) message = std::exchange(exception_, {});
    return message;
  }

 private:
  std::unique_ptr<OIIO::ImageInput> input_;
  Spec spec_;
  std::string exception_;
};

class OiioOutput final : public Output {
 public:
  explicit OiioOutput(std::unique_ptr<OIIO::ImageOutput> output) : output_(std::move(output)) {}

  bool open(const std::string& file, const Spec& spec) override {
    try {
      OIIO::ImageSpec s(spec.width, spec.height, spec.channels, toTypeDesc(spec.pixelType));
      if (static_cast<int>(spec.channelNames.size()) == spec.channels)
        s.channelnames = spec.channelNames;
      s.alpha_channel = spec.alphaChannel;
      for (const Attribute& a : spec.attributes)
        std::visit([&](const auto& v) { s.attribute(a.name, v); }, a.value);
      return output_->open(file, s);
    } catch (const std::exception& e) {
      exception_ = e.what();
      return false;
    }
  }

  bool writeRows(int y0, int y1, PixelType type, const void* data) override {
    if (!output_) return false;
    try {
      const OIIO::ImageSpec& s = output_->spec();
      return output_->write_scanlines(s.y + y0, s.y + y1, 0, toTypeDesc(type), data);
    } catch (const std::exception& e) {
      exception_ = e.what();
      return false;
    }
  }

  // Closes and destroys the output: OpenImageIO's OpenEXR writer (2.4.7) leaves part of a
  // texture-flagged file ("LatLong Environment") unflushed until the ImageOutput is destroyed,
  // and the caller renames the file into place right after this.
  bool close() override {
    bool ok = false;
    try {
      ok = output_->close();
      if (!ok) exception_ = errorOf(output_.get());
      output_.reset();
    } catch (const std::exception& e) {
      exception_ = e.what();
      ok = false;
    }
    return ok;
  }

  std::string error() override {
    std::string message = output_ ? errorOf(output_.get()) : std::string();
    if (message.empty()) message = std::exchange(exception_, {});
    return message;
  }

 private:
  std::unique_ptr<OIIO::ImageOutput> output_;
  std::string exception_;
};

// OpenImageIO 2.4.7 is not safe to open files on two threads at once: decode_icc_profile looks
// profile tag names up with std::unordered_map::operator[], which inserts the names it lacks into
// a shared static map (OpenImageIO issue #3756, fixed upstream after 2.4.7). Two TIFFs or JPEGs
// with ICC profiles opened at once then crashed or hung in the map (loadBracket reads its frames in
// parallel). Opens take this lock; reading pixels, the expensive part, stays parallel.
std::mutex gOpenMutex;

std::unique_ptr<Input> openInput(const std::string& path, std::string& error) {
  try {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // keep stored values: no premultiplication
    std::unique_lock<std::mutex> lock(gOpenMutex);
    auto input = OIIO::ImageInput::open(path, &config);
    if (!input) {
      error = errorOf<OIIO::ImageInput>(nullptr);
      return nullptr;
    }
    return std::make_unique<OiioInput>(std::move(input));
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
}

std::unique_ptr<Output> createOutput(const std::string& path, std::string& error) {
  try {
    auto output = OIIO::ImageOutput::create(path);
    if (!output) {
      error = errorOf<OIIO::ImageOutput>(nullptr);
      return nullptr;
    }
    return std::make_unique<OiioOutput>(std::move(output));
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
}

void setLimits(int imageSizeMB, int channels) {
  OIIO::attribute("limits:imagesize_MB", imageSizeMB);
  OIIO::attribute("limits:channels", channels);
}

constexpr Module kModule{kInterfaceVersion, &openInput, &createOutput, &setLimits};

}  // namespace
}  // namespace probe::detail::oiio

extern "C" __attribute__((visibility("default"))) const probe::detail::oiio::Module*
probe_oiio_module() {
  return &probe::detail::oiio::kModule;
}
