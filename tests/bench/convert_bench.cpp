// convert_bench: layout conversion, speed against error, beside a plain cv::remap reference
// (bilinear, pixel-centre correct, maps built per call) run in the same process on the same data.
//
//   convert_bench [--data ../shared/data] [--runs 5] [--quick] [--end-to-end] [--filter-above T]
//
// Prints two tables (see docs/benchmarks.md):
//  1. Per conversion: wall time (median), output megatexels/s, round-trip relative RMS error
//     (source -> target -> source, solid-angle weighted, over all RGB samples), and the energy
//     error (solid-angle integral of the target against the source's), for probe and the reference.
//  3. (--ball-camera, alone) The mirror ball's camera model: the direction error of an unwrap
//     (max and RMS, degrees) at 3, 5 and 10 ball diameters, perspective (--ball-distance) against
//     orthographic, and the unwrap's time beside the orthographic one.
//  2. The end-to-end job: a 4096 x 2048 lat-long .hdr to a 1024 RGBA16F KTX2 cube map (decode,
//     convert, encode), probe with all cores and with one, against the reference: in this
//     process, then as whole processes (`probe convert`, the reference as this program again).
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <glm/geometric.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/probe_file.h"
#include "process.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace probe::bench {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------- the cv::remap reference
// For every target texel, the source pixel position of its centre's direction in double
// precision (std::atan2 and friends, a plain loop), then cv::remap with INTER_LINEAR. Lat-long
// sources wrap horizontally (BORDER_WRAP); cube-type sources are remapped from the image as it is
// (texels beyond a face edge come from whatever is next to it in the image).
cv::Mat toMat(const Image& image) {
  cv::Mat m(image.height, image.width, CV_32FC3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const float* p = image.pixel(x, y);
      const int c = image.channels;
      m.at<cv::Vec3f>(y, x) = cv::Vec3f(p[0], p[c >= 3 ? 1 : 0], p[c >= 3 ? 2 : 0]);
    }
  return m;
}

Image fromMat(const cv::Mat& m, const LayoutGeometry& g) {
  Image out(m.cols, m.rows, 4);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      const cv::Vec3f v = m.at<cv::Vec3f>(y, x);
      float* p = out.pixel(x, y);
      const bool covered = pixelToDirection(g, x + 0.5, y + 0.5).has_value();
      for (int k = 0; k < 3; ++k) p[k] = covered ? std::max(0.0f, v[k]) : 0.0f;
      p[3] = covered ? 1.0f : 0.0f;
    }
  return out;
}

// Maps for a target geometry from a source geometry; positions in OpenCV's convention (pixel
// centres at integers).
void buildMaps(const LayoutGeometry& src, const LayoutGeometry& dst, cv::Mat& mx, cv::Mat& my) {
  mx.create(dst.height, dst.width, CV_32F);
  my.create(dst.height, dst.width, CV_32F);
  for (int y = 0; y < dst.height; ++y)
    for (int x = 0; x < dst.width; ++x) {
      const auto d = pixelToDirection(dst, x + 0.5, y + 0.5);
      std::array<double, 2> p{-1, -1};
      if (d) p = directionToPixel(src, *d);
      mx.at<float>(y, x) = static_cast<float>(p[0] - 0.5);
      my.at<float>(y, x) = static_cast<float>(p[1] - 0.5);
    }
}

Image referenceConvert(const cv::Mat& source, const LayoutGeometry& src,
                       const LayoutGeometry& dst) {
  cv::Mat mx, my, out;
  buildMaps(src, dst, mx, my);
  const int border = src.layout == Layout::LatLong ? cv::BORDER_WRAP : cv::BORDER_REPLICATE;
  cv::remap(source, out, mx, my, cv::INTER_LINEAR, border);
  return fromMat(out, dst);
}

// ------------------------------------------------------------------------------- measures
struct Errors {
  double rms = 0;     // relative, solid-angle weighted
  double energy = 0;  // relative, worst channel
};

std::array<double, 3> energyOf(const Image& image, const LayoutGeometry& g) {
  std::array<double, 3> e{0, 0, 0};
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double omega = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      if (omega <= 0) continue;
      const float* p = image.pixel(x, y);
      const int c = image.channels;
      for (int k = 0; k < 3; ++k) e[k] += p[c >= 3 ? k : 0] * omega;
    }
  return e;
}

double roundTripRms(const Image& source, const Image& back, const LayoutGeometry& g) {
  double num = 0, den = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double omega = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      if (omega <= 0) continue;
      const float* a = source.pixel(x, y);
      const float* b = back.pixel(x, y);
      const int c = source.channels;
      for (int k = 0; k < 3; ++k) {
        const double s = std::max(0.0f, a[c >= 3 ? k : 0]);
        num += omega * (b[k] - s) * (b[k] - s);
        den += omega * s * s;
      }
    }
  return std::sqrt(num / den);
}

double energyError(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  double worst = 0;
  for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(b[k] / a[k] - 1));
  return worst;
}

Image clampedCopy(const Image& image) {
  Image out = image;
  for (float& v : out.pixels)
    if (!(v >= 0) || !std::isfinite(v)) v = 0;
  return out;
}

Image upsample(const Image& image, int width) {
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf src(spec, const_cast<float*>(image.pixels.data()));
  const int height = width / 2;
  OIIO::ImageBuf dst = OIIO::ImageBufAlgo::resize(
      src, "", 0, OIIO::ROI(0, width, 0, height, 0, 1, 0, image.channels));
  Image out(width, height, image.channels);
  dst.get_pixels(OIIO::ROI(0, width, 0, height, 0, 1, 0, image.channels), OIIO::TypeDesc::FLOAT,
                 out.pixels.data());
  return out;
}

struct Case {
  std::string name;
  Image image;
  LayoutGeometry geometry;
};

struct Row {
  std::string source, conversion;
  double ms = 0, refMs = 0, mtexels = 0;
  Errors ours, ref;
};

void printRow(const Row& r) {
  std::printf(
      "| %-20s | %-24s | %8.1f | %8.1f | %5.2fx | %7.1f | %6.2f %% | %6.2f %% | %7.3f %% | %7.3f "
      "%% |\n",
      r.source.c_str(), r.conversion.c_str(), r.ms, r.refMs, r.refMs / r.ms, r.mtexels,
      100 * r.ours.rms, 100 * r.ref.rms, 100 * r.ours.energy, 100 * r.ref.energy);
  std::fflush(stdout);
}

double gFilterAbove = ConvertOptions{}.supersampleAbove;

Row runConversion(const Case& c, Layout to, int runs) {
  const Image source = clampedCopy(c.image);
  Environment env{source, c.geometry};
  env.prepared = false;
  const int face = defaultFaceSize(env);
  const auto size = layoutSizeForFace(to, face);
  const LayoutGeometry target = LayoutGeometry::of(to, size[0], size[1]);
  Row row;
  row.source = c.name + " " + std::to_string(c.image.width) + "x" + std::to_string(c.image.height);
  row.conversion = std::string(layoutName(c.geometry.layout)) + " -> " +
                   std::string(layoutName(to)) + " " + std::to_string(size[0]) + "x" +
                   std::to_string(size[1]);
  Image out;
  ConvertOptions copts;
  copts.supersampleAbove = gFilterAbove;
  row.ms = medianMs(runs, [&] { out = convertLayout(env, target, copts); });
  row.mtexels = static_cast<double>(target.width) * target.height / (row.ms * 1e3);
  Environment backEnv{out, target};
  const Image back = convertLayout(backEnv, c.geometry, copts);
  const auto e0 = energyOf(source, c.geometry);
  row.ours.rms = roundTripRms(source, back, c.geometry);
  row.ours.energy = energyError(e0, energyOf(out, target));

  const cv::Mat mat = toMat(source);
  Image refOut;
  row.refMs = medianMs(runs, [&] { refOut = referenceConvert(mat, c.geometry, target); });
  const Image refBack = referenceConvert(toMat(refOut), target, c.geometry);
  row.ref.rms = roundTripRms(source, refBack, c.geometry);
  row.ref.energy = energyError(e0, energyOf(refOut, target));
  return row;
}

// The reference job: cv::imread, maps built per face, cv::remap (bilinear, wrapping), the same
// KTX2 writer. Run in the bench's process, and as a process of its own (--reference-job).
void remapReference(const fs::path& hdr, const fs::path& ref) {
  const cv::Mat source = cv::imread(hdr.string(), cv::IMREAD_UNCHANGED);  // BGR float
  cv::Mat rgb;
  cv::cvtColor(source, rgb, cv::COLOR_BGR2RGB);
  const LayoutGeometry src = LayoutGeometry::of(Layout::LatLong, rgb.cols, rgb.rows);
  Cubemap cube(1024, 4);
  for (int f = 0; f < 6; ++f) {
    cv::Mat mx(1024, 1024, CV_32F), my(1024, 1024, CV_32F), out;
    for (int y = 0; y < 1024; ++y)
      for (int x = 0; x < 1024; ++x) {
        const Vec3 d = cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / 1024, (y + 0.5) / 1024);
        const auto p = directionToPixel(src, d);
        mx.at<float>(y, x) = static_cast<float>(p[0] - 0.5);
        my.at<float>(y, x) = static_cast<float>(p[1] - 0.5);
      }
    cv::remap(rgb, out, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
    float* o = cube.faces[f].pixels.data();
    for (int y = 0; y < 1024; ++y)
      for (int x = 0; x < 1024; ++x, o += 4) {
        const cv::Vec3f v = out.at<cv::Vec3f>(y, x);
        o[0] = v[0];
        o[1] = v[1];
        o[2] = v[2];
        o[3] = 1;
      }
  }
  writeKtx2(ref, cube);
}

// The end-to-end job: .hdr lat-long to a 1024 RGBA16F KTX2.
void endToEnd(const fs::path& hdr, int runs) {
  const fs::path dir = hdr.parent_path();
  const fs::path ours = dir / "ours.ktx2", ref = dir / "ref.ktx2";
  auto probeJob = [&](int threads) {
    const LoadedProbe probe = loadProbe(hdr.string(), {}, threads);
    ProbeSaveOptions save;
    save.size = 1024;
    saveProbe(probe, ours.string(), save, threads);
  };
  auto referenceJob = [&] { remapReference(hdr, ref); };
  std::vector<double> a, b, one;
  probeJob(0);
  referenceJob();
  probeJob(1);
  for (int i = 0; i < runs; ++i) {
    auto t0 = Clock::now();
    probeJob(0);
    a.push_back(secondsSince(t0) * 1e3);
    t0 = Clock::now();
    referenceJob();
    b.push_back(secondsSince(t0) * 1e3);
    t0 = Clock::now();
    probeJob(1);
    one.push_back(secondsSince(t0) * 1e3);
  }
  const double ma = median(a), mb = median(b), m1 = median(one);
  std::printf(
      "\n| end to end: 4096x2048 .hdr -> 1024 RGBA16F KTX2 | median ms | vs reference | vs cmft "
      "1.44 s |\n");
  std::printf("|---|---:|---:|---:|\n");
  std::printf("| probe, all cores | %.0f | %.2fx faster | %.2f of it |\n", ma, mb / ma, ma / 1440);
  std::printf("| probe, 1 thread | %.0f | %.2fx faster | %.2f of it |\n", m1, mb / m1, m1 / 1440);
  std::printf(
      "| cv::remap reference (imread, maps, remap, same KTX2 writer) | %.0f | 1 | %.2f of it |\n",
      mb, mb / 1440);
  std::printf("(%d runs each, interleaved; medians)\n", runs);
}

// The same job as whole processes (a user pays start-up, decode and write; issue 27's 4K
// regression hid in the start-up and the first touches of memory): `probe convert` with all cores
// and with one thread, and the reference as a process of its own (this bench again,
// --reference-job). Runs alternating after a warm-up round; medians.
void endToEndProcesses(const fs::path& hdr, int runs, const std::string& self) {
  const fs::path dir = hdr.parent_path();
  const std::string ours = (dir / "ours_process.ktx2").string(),
                    ref = (dir / "ref_process.ktx2").string();
  std::vector<double> a, one, b;
  for (int r = 0; r <= runs; ++r) {
    const ProcessRun pa = probeProcess({"convert", hdr.string(), "--size", "1024", "-o", ours});
    const ProcessRun pb = programProcess(self, {"--reference-job", hdr.string(), ref});
    const ProcessRun p1 =
        probeProcess({"convert", hdr.string(), "--size", "1024", "--threads", "1", "-o", ours});
    if (pa.status || pb.status || p1.status) {
      std::printf("(a run failed: %d %d %d)\n", pa.status, pb.status, p1.status);
      return;
    }
    if (r == 0) continue;
    a.push_back(pa.seconds * 1e3);
    b.push_back(pb.seconds * 1e3);
    one.push_back(p1.seconds * 1e3);
  }
  const double ma = median(a), mb = median(b), m1 = median(one);
  std::printf(
      "\n| whole processes: 4096x2048 .hdr -> 1024 RGBA16F KTX2 | median ms | vs reference |\n");
  std::printf("|---|---:|---:|\n");
  std::printf("| probe convert, all cores | %.0f | %.2fx faster |\n", ma, mb / ma);
  std::printf("| probe convert --threads 1 | %.0f | %.2fx faster |\n", m1, mb / m1);
  std::printf(
      "| cv::remap reference as a program (imread, maps, remap, same KTX2 writer) | %.0f | 1 |\n",
      mb);
  std::printf(
      "(%d runs each after a warm-up round, alternating; medians; issue 27's bar: at least 3x the "
      "reference, all cores)\n",
      runs);
}

}  // namespace
}  // namespace probe::bench

namespace probe::bench {
namespace {

// A 1024-px ball photographed from `diameters` away whose every pixel holds, instead of radiance,
// its true reflected direction (the simulator's ray tracing at the pixel's centre, + 2 to stay
// positive): unwrapped to a lat-long, each texel should hold its own direction. The error is the
// angle between the two (one bilinear tap, so interpolating the direction field is all that is
// added to the map's own error), out to 140 degrees from forward (beyond, the rim is clamped).
void ballCamera(int runs) {
  constexpr int kSize = 1024;
  std::printf(
      "\n| mirror ball 1024 px -> lat-long 2048 | model | max error (deg) | RMS error (deg) | "
      "median ms |"
      " time vs orthographic |\n|---|---|---:|---:|---:|---:|\n");
  for (double diameters : {3.0, 5.0, 10.0}) {
    const double L = 2 * diameters, apparent = 1 / std::sqrt(L * L - 1);
    Image ball(kSize, kSize, 3);
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        const double a = (x + 0.5 - 0.5 * kSize) / (0.5 * kSize),
                     b = (0.5 * kSize - y - 0.5) / (0.5 * kSize);
        const double X = a * apparent, Y = b * apparent;
        const double nx = X, ny = Y, nz = 1, len = std::sqrt(nx * nx + ny * ny + nz * nz);
        const double dx = nx / len, dy = ny / len, dz = nz / len;
        const double bb = dz * L, disc = std::max(0.0, bb * bb - (L * L - 1));
        const double t = bb - std::sqrt(disc);
        const double px = t * dx, py = t * dy, pz = t * dz - L;  // the normal
        const double dn = dx * px + dy * py + dz * pz;
        float* out = ball.pixel(x, y);
        out[0] = static_cast<float>(dx - 2 * dn * px + 2);
        out[1] = static_cast<float>(dy - 2 * dn * py + 2);
        out[2] = static_cast<float>(dz - 2 * dn * pz + 2);
      }
    const LayoutGeometry target = LayoutGeometry::of(Layout::LatLong, 2048, 1024);
    ConvertOptions options;
    options.filter = false;
    double orthoMs = 0;
    for (bool perspective : {false, true}) {
      LayoutGeometry g = LayoutGeometry::of(Layout::MirrorBall, kSize, kSize);
      if (perspective) g.ballDistance = diameters;
      Image out;
      const double ms =
          medianMs(runs, [&] { out = convertLayout(Environment(ball, g), target, options); });
      if (!perspective) orthoMs = ms;
      double worst = 0, sum2 = 0, weight = 0;
      const double keep = std::cos(140 * kPi / 180);
      for (int y = 0; y < target.height; ++y)
        for (int x = 0; x < target.width; ++x) {
          const Vec3 d = *pixelToDirection(target, x + 0.5, y + 0.5);
          if (-d.z < keep) continue;
          const Vec3 got{out.at(x, y, 0) - 2.0, out.at(x, y, 1) - 2.0, out.at(x, y, 2) - 2.0};
          const double e =
              180 / kPi * std::atan2(glm::length(glm::cross(got, d)), glm::dot(got, d));
          const double w = solidAnglePerPixel(target, x + 0.5, y + 0.5);
          worst = std::max(worst, e);
          sum2 += w * e * e;
          weight += w;
        }
      std::printf("| %.0f diameters | %s | %.4f | %.4f | %.1f | %.2fx |\n", diameters,
                  perspective ? "perspective" : "orthographic", worst, std::sqrt(sum2 / weight), ms,
                  ms / orthoMs);
    }
  }
}

}  // namespace
}  // namespace probe::bench

int main(int argc, char** argv) {
  using namespace probe;
  using namespace probe::bench;
  if (argc == 4 && std::string(argv[1]) == "--reference-job") {  // the whole-process table's peer
    remapReference(argv[2], argv[3]);
    return 0;
  }
  fs::path data = test::sharedData();
  int runs = 5;
  bool quick = false, e2eOnly = false, ballOnly = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      data = argv[++i];
    else if (a == "--runs" && i + 1 < argc)
      runs = std::atoi(argv[++i]);
    else if (a == "--quick")
      quick = true;
    else if (a == "--end-to-end")
      e2eOnly = true;
    else if (a == "--filter-above" && i + 1 < argc)
      gFilterAbove = std::atof(argv[++i]);
    else if (a == "--ball-camera")
      ballOnly = true;
  }
  if (ballOnly) {
    ballCamera(runs);
    return 0;
  }
  const fs::path probes = data / "probes";
  std::vector<Case> cases;
  std::vector<Image> latlongs;
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    Image image = readImage(probes / "latlong" / (std::string(name) + ".exr"));
    cases.push_back({name, image, LayoutGeometry::of(Layout::LatLong, image.width, image.height)});
    latlongs.push_back(std::move(image));
  }
  const int originals = static_cast<int>(cases.size());
  for (int width : {2048, 4096}) {
    if (quick && width == 4096) continue;
    for (int i = 0; i < originals; ++i) {
      Image up = upsample(clampedCopy(latlongs[i]), width);
      cases.push_back(
          {cases[i].name, up, LayoutGeometry::of(Layout::LatLong, up.width, up.height)});
    }
  }
  for (const char* name : {"grace_cross", "rnl_cross", "stpeters_cross"}) {
    Image image = readImage(probes / "cross" / (std::string(name) + ".hdr"));
    cases.push_back({name, image, LayoutGeometry::of(Layout::VCross, image.width, image.height)});
  }
  {
    Image image = readImage(probes / "angular" / "rnl_probe.hdr");
    cases.push_back(
        {"rnl_probe", image, LayoutGeometry::of(Layout::Angular, image.width, image.height)});
  }

  if (e2eOnly) cases.clear();
  std::printf(
      "| source | conversion (default size) | probe ms | remap ms | speed | Mtexel/s | round trip "
      "probe | round trip remap | energy probe | energy remap |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<double> rmsOurs, rmsRef, speed;
  std::vector<double> rms2048Ours, rms2048Ref;
  for (const Case& c : cases) {
    std::vector<Layout> targets;
    if (c.geometry.layout == Layout::LatLong) targets = {Layout::HStrip, Layout::Angular};
    if (c.geometry.layout == Layout::VCross) targets = {Layout::LatLong, Layout::Angular};
    if (c.geometry.layout == Layout::Angular) targets = {Layout::LatLong, Layout::VCross};
    for (Layout to : targets) {
      const Row r = runConversion(c, to, runs);
      printRow(r);
      rmsOurs.push_back(r.ours.rms);
      rmsRef.push_back(r.ref.rms);
      speed.push_back(r.refMs / r.ms);
      if (c.geometry.layout == Layout::LatLong && c.image.width == 2048 && to == Layout::HStrip) {
        rms2048Ours.push_back(r.ours.rms);
        rms2048Ref.push_back(r.ref.rms);
      }
    }
  }
  if (!e2eOnly)
    std::printf(
        "\nmean round-trip relative RMS: probe %.2f %%, remap %.2f %%; median speed ratio %.2fx\n",
        100 * mean(rmsOurs), 100 * mean(rmsRef), median(speed));
  if (!rms2048Ours.empty())
    std::printf(
        "2048x1024 lat-long -> 512 cube -> lat-long: probe %.2f %%, remap %.2f %% mean relative "
        "RMS\n",
        100 * mean(rms2048Ours), 100 * mean(rms2048Ref));
  if (!quick) {
    test::TempDir dir;
    const fs::path hdr = dir.path() / "sunset_4096.hdr";
    writeImage(hdr, upsample(clampedCopy(latlongs[5]), 4096));
    endToEnd(hdr, runs);
    endToEndProcesses(hdr, runs, fs::canonical("/proc/self/exe").string());
  }
  return 0;
}
