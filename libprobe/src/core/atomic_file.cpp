#include "probe/core/atomic_file.h"

#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <system_error>

#include "probe/core/error.h"

namespace probe {
namespace {

// Temporaries that a fatal signal must remove. Fixed storage, because the handler may only
// touch memory that needs no allocation or lock (unlink() is async-signal-safe).
constexpr int kSlots = 64;
constexpr std::size_t kPathBytes = 4096;
struct Slot {
  std::atomic<bool> used{false};
  std::atomic<bool> live{false};
  char path[kPathBytes];
};
std::array<Slot, kSlots> g_slots;

extern "C" void removeTemporariesAndDie(int signal) {
  for (Slot& slot : g_slots) {
    if (slot.live.load(std::memory_order_acquire)) ::unlink(slot.path);
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

void installHandlersOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction current {};
      if (sigaction(signal, nullptr, &current) == 0 && current.sa_handler == SIG_DFL) {
        struct sigaction ours {};
        ours.sa_handler = removeTemporariesAndDie;
        sigemptyset(&ours.sa_mask);
        sigaction(signal, &ours, nullptr);
      }
    }
  });
}

int claimSlot(const std::string& path) {
  if (path.size() >= kPathBytes) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (g_slots[i].used.compare_exchange_strong(expected, true)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].live.store(true, std::memory_order_release);
      return i;
    }
  }
  return -1;  // more than kSlots outputs at once: still atomic, just not cleaned on a signal
}

void releaseSlot(int slot) {
  if (slot < 0) return;
  g_slots[slot].live.store(false, std::memory_order_release);
  g_slots[slot].used.store(false, std::memory_order_release);
}

std::filesystem::path temporaryBeside(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path name = "." + target.filename().string() + ".probe-tmp-" +
                               std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return target.parent_path() / name;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  if (target_.filename().empty()) throw Error(target_, "output path names no file");
  temp_ = temporaryBeside(target_);
  installHandlersOnce();
  slot_ = claimSlot(temp_.string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_, ignored);
  }
  releaseSlot(slot_);
}

void AtomicFile::commit() {
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp_, ignored);
    releaseSlot(slot_);
    slot_ = -1;
    committed_ = true;  // nothing left to clean
    throw Error(target_, "cannot write: " + ec.message());
  }
  committed_ = true;
  releaseSlot(slot_);
  slot_ = -1;
}

void writeTextFile(const std::filesystem::path& path, const std::string& text) {
  AtomicFile file(path);
  {
    std::ofstream out(file.tempPath(), std::ios::binary);
    out << text;
    if (!out) throw Error(path, "cannot write");
  }
  file.commit();
}

}  // namespace probe
