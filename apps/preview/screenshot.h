// F12: the window's pixels as they are on screen (the frame and the overlay) to a PNG, and the
// renderer's HDR scene buffer beside it to an OpenEXR, named probe-preview-TIME-N.
#pragma once

#include <string>

#include "preview/renderer.h"

namespace probe::preview {

// Reads the default framebuffer (`width` x `height`) before it is swapped. Prints the names it
// wrote; a write that fails is one line on stderr, and the viewer goes on.
void saveScreenshot(const Renderer& renderer, int width, int height, const std::string& dir);

}  // namespace probe::preview
