// `probe preview`'s overlay, drawn with Dear ImGui over the frame: the probe and mesh on screen
// (or why not), every value the keys change with the keys that change it, the luminance
// histogram (L), the value under the cursor, the frame time; and the key table (F1).
#pragma once

#include <string>

#include "preview/assets.h"
#include "preview/controls.h"
#include "preview/renderer.h"

namespace probe::preview {

// Between Window::beginOverlay and endOverlay. `frameMs` is the smoothed frame time, `glName`
// the GL context's description.
void drawOverlay(const ViewerState& state, const Assets& assets, const Renderer& renderer,
                 double frameMs, const std::string& glName);

}  // namespace probe::preview
