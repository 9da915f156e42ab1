// The previewer's --script: synthetic input, one item per frame, played through the window's
// GLFW callbacks (script_player.h). Parsed here, apart from any window, so that a fuzz target can
// feed it (tests/fuzz/fuzz_script.cpp). Items, comma-separated: a key with Ctrl+ / Shift+
// modifiers (A-Z, 0-9, F1-F12, Space, Left, Right, Up, Down, Esc), drag:left|right:DX:DY,
// move:X:Y, click:middle, scroll:DY, drop:FILE[;FILE], wait-reload. Anything else throws
// probe::Error naming the item.
#pragma once

#include <string>
#include <vector>

namespace probe::preview {

// One item of a --script: a key with modifiers, a drag or a scroll.
struct ScriptItem {
  int key = 0, mods = 0;
  int button = -1;
  double dx = 0, dy = 0, scroll = 0;
  bool isScroll = false;
  std::vector<std::string> drop;  // files dropped on the window ("drop:A;B")
  bool waitReload =
      false;  // "wait-reload": hold the script until a watched probe reloads (30 s at most)
  bool isMove = false;   // "move:X:Y": the cursor to window position (X, Y), no button
  bool isClick = false;  // "click:middle": a middle-button press and release where the cursor is
};

// GLFW's code of a key name (E, F12, Space), -1 for none.
int keyByName(const std::string& name);
std::vector<ScriptItem> parseScript(const std::string& text);

}  // namespace probe::preview
