// The previewer's --script parser (apps/preview/script.h): any text either parses into items,
// each of one kind with its fields in range, or throws probe::Error; nothing else.
#include "fuzz_common.h"
#include "preview/script.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectOnlyProbeErrors("parseScript", [&] {
    for (const preview::ScriptItem& item : preview::parseScript(text)) {
      const int kinds = (item.key > 0) + (item.button >= 0 && !item.isClick) + item.isScroll +
                        !item.drop.empty() + item.waitReload + item.isMove + item.isClick;
      if (kinds != 1) std::abort();
      if (item.key < 0 || (item.mods & ~3) != 0) std::abort();  // GLFW_MOD_SHIFT | GLFW_MOD_CONTROL
      for (const std::string& f : item.drop)
        if (f.empty()) std::abort();
    }
  });
  return 0;
}
