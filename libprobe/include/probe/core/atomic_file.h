// AtomicFile: the write-to-a-temporary-then-rename rule every output of probe follows.
//
//   AtomicFile out(target);          // picks a temporary name beside target
//   writeEverything(out.tempPath());
//   out.commit();                    // renames over target; without it the temporary is removed
//
// The temporary lives in the target's folder (so the rename is atomic on POSIX file systems)
// and is hidden (".name.probe-tmp-PID-N"). While one is open, SIGINT, SIGTERM and SIGHUP remove
// it before the process dies, unless the program installed its own handlers first.
#pragma once

#include <filesystem>
#include <string>

namespace probe {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& target() const noexcept { return target_; }
  const std::filesystem::path& tempPath() const noexcept { return temp_; }

  // Renames the temporary over the target. Throws probe::Error (naming the target) on failure,
  // in which case the temporary is removed and the target is left as it was.
  void commit();
  bool committed() const noexcept { return committed_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  int slot_ = -1;
  bool committed_ = false;
};

// Writes a whole text file through an AtomicFile (CSV curves, SVG plots, exposure lists).
void writeTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace probe
