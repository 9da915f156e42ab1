#include "preview/script.h"

#define GLFW_INCLUDE_NONE  // key codes only
#include <GLFW/glfw3.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include "probe/core/error.h"

namespace probe::preview {

int keyByName(const std::string& name) {
  static const std::map<std::string, int> named = {
      {"space", GLFW_KEY_SPACE}, {"left", GLFW_KEY_LEFT}, {"right", GLFW_KEY_RIGHT},
      {"up", GLFW_KEY_UP},       {"down", GLFW_KEY_DOWN}, {"escape", GLFW_KEY_ESCAPE},
      {"esc", GLFW_KEY_ESCAPE}};
  std::string lower;
  for (char c : name) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (auto it = named.find(lower); it != named.end()) return it->second;
  if (lower.size() == 1 && lower[0] >= 'a' && lower[0] <= 'z') return GLFW_KEY_A + (lower[0] - 'a');
  if (lower.size() == 1 && lower[0] >= '0' && lower[0] <= '9') return GLFW_KEY_0 + (lower[0] - '0');
  if (lower.size() >= 2 && lower[0] == 'f') {
    const int n = std::atoi(lower.c_str() + 1);
    if (n >= 1 && n <= 12) return GLFW_KEY_F1 + n - 1;
  }
  return -1;
}

std::vector<ScriptItem> parseScript(const std::string& text) {
  std::vector<ScriptItem> items;
  std::string token;
  std::istringstream in(text);
  while (std::getline(in, token, ',')) {
    token.erase(0, token.find_first_not_of(" \t"));
    token.erase(token.find_last_not_of(" \t") + 1);
    if (token.empty()) continue;
    ScriptItem item;
    if (token.rfind("drag:", 0) == 0) {
      char button[16] = {};
      if (std::sscanf(token.c_str(), "drag:%15[a-z]:%lf:%lf", button, &item.dx, &item.dy) != 3 ||
          (std::string(button) != "left" && std::string(button) != "right"))
        throw Error("--script: '" + token + "': use drag:left:DX:DY or drag:right:DX:DY");
      item.button =
          std::string(button) == "left" ? GLFW_MOUSE_BUTTON_LEFT : GLFW_MOUSE_BUTTON_RIGHT;
    } else if (token.rfind("move:", 0) == 0) {
      item.isMove = true;
      if (std::sscanf(token.c_str(), "move:%lf:%lf", &item.dx, &item.dy) != 2)
        throw Error("--script: '" + token + "': use move:X:Y (window pixels)");
    } else if (token == "click:middle") {
      item.isClick = true;
      item.button = GLFW_MOUSE_BUTTON_MIDDLE;
    } else if (token == "wait-reload") {
      item.waitReload = true;
    } else if (token.rfind("drop:", 0) == 0) {
      std::istringstream files(token.substr(5));
      for (std::string f; std::getline(files, f, ';');)
        if (!f.empty()) item.drop.push_back(f);
      if (item.drop.empty())
        throw Error("--script: '" + token + "': use drop:FILE or drop:FILE;FILE");
    } else if (token.rfind("scroll:", 0) == 0) {
      item.isScroll = true;
      item.scroll = std::atof(token.c_str() + 7);
    } else {
      std::string name = token;
      for (;;) {
        const std::size_t plus = name.find('+');
        if (plus == std::string::npos || plus + 1 == name.size()) break;
        std::string mod = name.substr(0, plus);
        for (char& c : mod) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (mod == "ctrl")
          item.mods |= GLFW_MOD_CONTROL;
        else if (mod == "shift")
          item.mods |= GLFW_MOD_SHIFT;
        else
          throw Error("--script: '" + token + "': modifiers are Ctrl+ and Shift+");
        name = name.substr(plus + 1);
      }
      item.key = keyByName(name);
      if (item.key < 0)
        throw Error("--script: '" + token +
                    "' is not a key (A-Z, 0-9, F1-F12, Space, Left, Right, Esc), drag:, move:, "
                    "click:middle, scroll:, drop: or wait-reload");
    }
    items.push_back(item);
  }
  return items;
}

}  // namespace probe::preview
