// Exposure metadata of a photograph, as far as the file tells it (EXIF through OpenImageIO).
// A value the file does not give, or gives as zero or negative, is unknown (std::nullopt):
// never a silent zero that would later divide or weight an exposure.
#pragma once

#include <optional>
#include <string>

#include "probe/core/attributes.h"

namespace probe {

struct ExposureInfo {
  std::optional<double> exposureTime;  // seconds
  std::optional<double> fNumber;       // aperture f-number N
  std::optional<double> iso;           // ISO speed (photographic sensitivity)

  bool empty() const noexcept { return !exposureTime && !fNumber && !iso; }
};

// Reads ExposureTime, FNumber and ISO from image attributes named as OpenImageIO names EXIF
// ("ExposureTime", "FNumber", "Exif:ISOSpeedRatings" / "Exif:PhotographicSensitivity").
ExposureInfo exposureFromAttributes(const Attributes& attributes);

// "1/250 s, f/8, ISO 100" with unknown parts left out; "unknown" when nothing is known.
std::string describe(const ExposureInfo& exposure);

// Formats seconds as photographers write them: "1/250" below one second when the reciprocal is
// (nearly) whole, "2.5" otherwise.
std::string formatSeconds(double seconds);

}  // namespace probe
