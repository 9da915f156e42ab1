// Files whose headers claim 16384 x 16384 pixels (and more channels, and far-off data windows)
// but hold almost nothing: `probe info` must refuse each with one line naming the file, exit 1,
// and stay within a stated peak memory: the peak of reading a small valid file plus 128 MiB
// (pixels decode in bands of about 16 MB into a buffer that grows only as data decodes; a
// header's claim alone allocates nothing). Peak RSS per child process comes from wait4's rusage.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "probe/core/image.h"
#include "probe/core/image_io.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe::test {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzzData = fs::path(PROBE_SHARED_DATA) / "fuzz";

struct Measured {
  int exitCode = -1;
  long peakKiB = 0;
  std::string err;
};

// `probe ARGS...` as a child process, its peak resident memory from wait4.
Measured runMeasured(const std::vector<std::string>& args) {
  TempDir capture;
  const std::string errPath = (capture / "err").string();
  std::vector<std::string> argv = {PROBE_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_RDWR);
    const int err = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ::dup2(devnull, 0);
    ::dup2(devnull, 1);
    ::dup2(err, 2);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  Measured m;
  int status = 0;
  struct rusage usage {};
  if (pid > 0 && ::wait4(pid, &status, 0, &usage) == pid) {
    m.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    m.peakKiB = usage.ru_maxrss;
  }
  m.err = readBytes(errPath);
  return m;
}

std::uint32_t readU32(const std::string& b, std::size_t at) {
  return static_cast<std::uint8_t>(b[at]) | static_cast<std::uint8_t>(b[at + 1]) << 8 |
         static_cast<std::uint8_t>(b[at + 2]) << 16 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 3])) << 24;
}
std::uint16_t readU16(const std::string& b, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<std::uint8_t>(b[at]) |
                                    static_cast<std::uint8_t>(b[at + 1]) << 8);
}

CodeImage smallImage() {
  CodeImage image;
  image.width = image.height = 16;
  image.channels = 3;
  image.bitsPerSample = 8;
  image.codes.assign(16 * 16 * 3, 0);
  for (std::size_t i = 0; i < image.codes.size(); ++i)
    image.codes[i] = static_cast<std::uint16_t>(i * 37 % 251);
  return image;
}

// A real 16 x 16 JPEG whose frame header is changed to claim 16384 x 16384 (baseline, or
// progressive: libjpeg then sets up whole-image coefficient buffers), cut after its scan header.
std::string hostileJpeg(const fs::path& dir, bool progressive) {
  const fs::path small = dir / "small.jpg";
  writeCodeImage(small, smallImage());
  std::string b = readBytes(small);
  const std::size_t sof = b.find("\xFF\xC0");
  const std::size_t sos = b.find("\xFF\xDA");
  EXPECT_NE(sof, std::string::npos);
  EXPECT_NE(sos, std::string::npos);
  if (sof == std::string::npos || sos == std::string::npos) return b;
  if (progressive) b[sof + 1] = '\xC2';
  // SOF: marker(2) length(2) precision(1) height(2) width(2), big-endian.
  b[sof + 5] = '\x40';
  b[sof + 6] = '\x00';
  b[sof + 7] = '\x40';
  b[sof + 8] = '\x00';
  const std::size_t sosLength =
      static_cast<std::uint8_t>(b[sos + 2]) << 8 | static_cast<std::uint8_t>(b[sos + 3]);
  return b.substr(0, sos + 2 + sosLength) + "\xFF\xD9";
}

// A real 16 x 16 TIFF whose ImageWidth and ImageLength tags are changed to 16384.
std::string hostileTiff(const fs::path& dir) {
  const fs::path small = dir / "small.tif";
  writeCodeImage(small, smallImage());
  std::string b = readBytes(small);
  EXPECT_EQ(b.substr(0, 2), "II");
  const std::uint32_t ifd = readU32(b, 4);
  const std::uint16_t entries = readU16(b, ifd);
  int patched = 0;
  for (std::uint16_t e = 0; e < entries; ++e) {
    const std::size_t at = ifd + 2 + 12u * e;
    const std::uint16_t tag = readU16(b, at), type = readU16(b, at + 2);
    if (tag != 256 && tag != 257) continue;
    b[at + 8] = '\x00';
    b[at + 9] = '\x40';  // 16384 little-endian, as SHORT (type 3) or LONG (type 4)
    if (type == 4) b[at + 10] = b[at + 11] = '\x00';
    ++patched;
  }
  EXPECT_EQ(patched, 2) << "the TIFF writer's tags changed";
  return b;
}

// `probe info FILE` refuses the file: exit 1, one error line naming it (and `problem`, where
// given), and a peak RSS of at most `allowed` KiB (printed beside a valid file's `baseline`).
void expectRefusedWithin(const fs::path& file, long baseline, long allowed,
                         const char* problem = nullptr) {
  const Measured m = runMeasured({"info", file.string()});
  std::printf("%-40s exit %d, peak %6.1f MiB (a valid 16x16 file: %.1f MiB)\n",
              file.filename().c_str(), m.exitCode, m.peakKiB / 1024.0, baseline / 1024.0);
  EXPECT_EQ(m.exitCode, 1) << file << ": " << m.err;
  EXPECT_LE(m.peakKiB, allowed) << file << " peaked at " << m.peakKiB / 1024 << " MiB; allowed "
                                << allowed / 1024 << " MiB";
  const RunResult r{m.exitCode, "", m.err};
  ASSERT_EQ(r.errLines().size(), 1u) << file << ": " << m.err;
  EXPECT_NE(m.err.find(file.filename().string()), std::string::npos) << m.err;
  if (problem) {
    EXPECT_NE(m.err.find(problem), std::string::npos) << m.err;
  }
}

long baselinePeakKiB(const fs::path& dir) {
  const fs::path small = dir / "valid.png";
  writeCodeImage(small, smallImage());
  const Measured m = runMeasured({"info", small.string()});
  EXPECT_EQ(m.exitCode, 0) << m.err;
  return m.peakKiB;
}

TEST(HostileFiles, HugeHeadersAreRefusedWithinAStatedPeakMemory) {
  // The shared data must be there: a fixture that cannot start fails.
  ASSERT_TRUE(fs::is_directory(kFuzzData)) << kFuzzData << " is missing";
  TempDir dir;
  std::vector<fs::path> files;
  for (const char* name : {"hdr_16k.hdr", "png_16k_rgba8.png", "png_16k_rgba16.png",
                           "exr_16k_4ch.exr", "exr_16k_64ch.exr"}) {
    ASSERT_TRUE(fs::is_regular_file(kFuzzData / name)) << kFuzzData / name << " is missing";
    files.push_back(kFuzzData / name);
  }
  writeBytes(dir / "jpeg_16k.jpg", hostileJpeg(dir.path(), false));
  writeBytes(dir / "jpeg_16k_progressive.jpg", hostileJpeg(dir.path(), true));
  writeBytes(dir / "tiff_16k.tif", hostileTiff(dir.path()));
  files.push_back(dir / "jpeg_16k.jpg");
  files.push_back(dir / "jpeg_16k_progressive.jpg");
  files.push_back(dir / "tiff_16k.tif");

  const long baseline = baselinePeakKiB(dir.path());
#if defined(PROBE_SANITIZED)
  // Under ASan the reserved (untouched) buffer still costs its shadow, an eighth of its size,
  // and freed memory waits in quarantine: the release build's run holds the stated bound.
  const long allowed = baseline + 768 * 1024;
#else
  const long allowed = baseline + 128 * 1024;
#endif
  for (const fs::path& file : files) expectRefusedWithin(file, baseline, allowed);
}

// The inputs fuzzing found inside the installed libraries (tests/fuzz/upstream/README.md): before
// probe's checks on the container, each reached OpenEXR 3.1.5 (a 1.9 GB string attribute),
// libpng 1.6.39 (a 1.6 GB text chunk) or OpenImageIO 2.4.7 (an IPTC read past its buffer). Each
// is now refused before the library opens it, with one line naming the file and the problem, at a
// valid file's peak memory (+ 16 MiB: nothing is allocated at a claimed size).
TEST(HostileFiles, UpstreamBlowUpsAreRefusedBeforeTheLibrariesOpenThem) {
  const fs::path upstream = fs::path(PROBE_SOURCE_DIR) / "tests/fuzz/upstream";
  struct Case {
    const char* file;
    const char* problem;
  };
  const Case cases[] = {
      {"fuzz_image_exr/regress-exr-string-attribute-1.9GB.exr",
       "OpenEXR header attribute 'Exif:ImageHistory' (string) claims 1949245551 bytes, but only "
       "829 remain"},
      {"fuzz_image_png/regress-png-text-chunk-1.6GB.png",
       "PNG chunk 'tEXt' claims 1677721735 bytes, but only 252 remain"},
      {"fuzz_image_jpg/regress-jpg-iptc-heap-overflow.jpg",
       "JPEG APP13 IPTC block claims 136 bytes, but its segment holds only 56"},
      {"fuzz_image_exr/regress-exr-chlist-declared-short-2GB-line-buffer.exr",
       "OpenEXR header attribute 'channels' (chlist) declares 73 bytes, but its value takes 74"},
      {"fuzz_image_jpg/regress-jpg-app13-without-nul.jpg",
       "JPEG APP13 segment of 162 bytes has no NUL-terminated identifier"},
      // Found by fuzz_image_jpg in a fresh clone's test run: the APP13 segment behind an APP0 of
      // length 0, which libjpeg reads past (the walk used to stop there); ASan saw OpenImageIO's
      // strcmp read past the segment.
      {"fuzz_image_jpg/regress-jpg-app13-without-nul-behind-bogus-app0.jpg",
       "JPEG APP13 segment of 162 bytes has no NUL-terminated identifier"},
      // The same file with that segment as APP2, which OpenImageIO strcmps with "ICC_PROFILE".
      {"fuzz_image_jpg/regress-jpg-app2-without-nul.jpg",
       "JPEG APP2 segment of 162 bytes has no NUL-terminated identifier"},
  };
  TempDir dir;
  const long baseline = baselinePeakKiB(dir.path());
  const long allowed = baseline + 16 * 1024;
  for (const Case& c : cases) {
    const fs::path file = upstream / c.file;
    ASSERT_TRUE(fs::is_regular_file(file)) << file << " is missing";
    expectRefusedWithin(file, baseline, allowed, c.problem);
  }
}

// The memory budget is the caller's to set: a 64-channel 16384 x 16384 claim (64 GiB of float)
// passes the pixel and channel limits and is refused by the budget before any allocation; a
// budget below a valid image's size refuses it, naming the sizes.
TEST(HostileFiles, TheMemoryBudgetRefusesBeforeAllocating) {
  ASSERT_TRUE(fs::is_regular_file(kFuzzData / "exr_16k_64ch.exr"));
  const Measured huge = runMeasured({"info", (kFuzzData / "exr_16k_64ch.exr").string()});
  EXPECT_EQ(huge.exitCode, 1);
  EXPECT_NE(huge.err.find("decoding needs 64.00 GiB, more than the memory budget"),
            std::string::npos)
      << huge.err;

  TempDir dir;
  writeCodeImage(dir / "valid.png", smallImage());
  const RunResult ok = runProbe({"info", (dir / "valid.png").string(), "--max-memory", "1M"});
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
  // An 8-bit file is read as codes: 16 x 16 x 3 samples of 2 bytes = 1536 bytes.
  const RunResult refused =
      runProbe({"info", (dir / "valid.png").string(), "--max-memory", "1000"});
  EXPECT_EQ(refused.exitCode, 1);
  EXPECT_NE(refused.err.find("more than the memory budget"), std::string::npos) << refused.err;
  const RunResult bad = runProbe({"info", (dir / "valid.png").string(), "--max-memory", "lots"});
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("--max-memory lots"), std::string::npos) << bad.err;
}

// A valid OpenEXR file whose data window starts at y = 1073741000: read through OpenEXR's own
// slice arithmetic (no out-of-range pointer in probe's code; the sanitizer build would stop).
TEST(HostileFiles, AFarOffDataWindowReadsCleanly) {
  ASSERT_TRUE(fs::is_regular_file(kFuzzData / "exr_large_origin.exr"));
  const RunResult r = runProbe({"info", (kFuzzData / "exr_large_origin.exr").string()});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("16384 x 1"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace probe::test
