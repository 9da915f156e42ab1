// Cube map files, both kinds: KTX2 (ktx2.h) and six face files (cube_faces.h). Code that needs
// one kind includes its own header; this one stays for code written against both.
#pragma once

#include "probe/layout/cube_faces.h"
#include "probe/layout/ktx2.h"
