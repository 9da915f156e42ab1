// A 3 x 3 morphological opening of masks that are costly to evaluate, computed only where it can
// keep anything (deghosting's motion test and its noise model's exclusions; deghost.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "../core/parallel.h"

namespace probe::detail {

// Whether v is on the lattice of rows (or columns) 0, 3, 6, ... and the last of `size`.
inline bool onOpeningLattice(int v, int size) { return v % 3 == 0 || v == size - 1; }

// The cells of a width x height grid that a 3 x 3 opening keeps of each of `layers` masks (as
// cv::morphologyEx(MORPH_OPEN) with a 3 x 3 rectangle and its default border computes it: cells
// outside the grid ignored by the erosion and by the dilation), per layer, with repeats.
// `test(x, y, flags)` evaluates every layer's mask at a cell at once: it sets flags[k] (zeroed
// before the call) to 1 where layer k holds.
//
// Exact, and cheap where the masks hold on few cells: every 3 x 3 window of the grid, cut by its
// edges or not, holds a cell of the lattice (onOpeningLattice in x and in y), so a layer that
// holds on no lattice cell opens to nothing; an erosion can hold only at a cell within 1 of a
// lattice cell where its layer holds (the lattice cell of its window), and it reads the cells
// within 1 of it. So the masks are evaluated on the lattice (a ninth of the grid), then in the
// 5 x 5 patch round each lattice cell where any layer holds, and the opening is computed there.
// `test` is called from several threads at once.
template <typename Test>
std::vector<std::vector<cv::Point>> openedCells(int width, int height, int layers, Test&& test,
                                                int threads) {
  std::vector<std::vector<cv::Point>> kept(static_cast<std::size_t>(layers));
  if (width <= 0 || height <= 0 || layers <= 0) return kept;
  const std::size_t L = static_cast<std::size_t>(layers);
  // The lattice cells where some layer holds, per grid row.
  std::vector<std::vector<cv::Point>> seedRows(static_cast<std::size_t>(height));
  parallelFor(height, threads, [&](int y) {
    if (!onOpeningLattice(y, height)) return;
    std::vector<std::uint8_t> flags(L);
    for (int x = 0; x < width; ++x) {
      if (!onOpeningLattice(x, width)) continue;
      std::fill(flags.begin(), flags.end(), 0);
      test(x, y, flags.data());
      if (std::find(flags.begin(), flags.end(), 1) != flags.end())
        seedRows[static_cast<std::size_t>(y)].emplace_back(x, y);
    }
  });
  std::vector<cv::Point> seeds;
  for (const auto& row : seedRows) seeds.insert(seeds.end(), row.begin(), row.end());
  auto inGrid = [&](int x, int y) { return x >= 0 && y >= 0 && x < width && y < height; };
  // Each seed's opened cells per layer, made in parallel and gathered in seed order.
  std::vector<std::vector<std::vector<cv::Point>>> found(seeds.size());
  parallelFor(static_cast<int>(seeds.size()), threads, [&](int i) {
    const cv::Point c = seeds[static_cast<std::size_t>(i)];
    // The patch (x - 2 .. x + 2) x (y - 2 .. y + 2), row-major, every layer's flag per cell
    // (cells outside the grid left 0: they are never read).
    std::vector<std::uint8_t> patch(25 * L, 0);
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx)
        if (inGrid(c.x + dx, c.y + dy))
          test(c.x + dx, c.y + dy,
               patch.data() + static_cast<std::size_t>((dy + 2) * 5 + dx + 2) * L);
    auto at = [&](int dx, int dy, std::size_t k) {
      return patch[static_cast<std::size_t>((dy + 2) * 5 + dx + 2) * L + k] != 0;
    };
    std::vector<std::vector<cv::Point>>& out = found[static_cast<std::size_t>(i)];
    out.resize(L);
    for (std::size_t k = 0; k < L; ++k) {
      if (!at(0, 0, k)) continue;  // the seed's own window holds only if the seed does
      for (int qy = -1; qy <= 1; ++qy)
        for (int qx = -1; qx <= 1; ++qx) {
          if (!inGrid(c.x + qx, c.y + qy)) continue;
          bool eroded = true;  // every cell of q's window within the grid holds
          for (int sy = qy - 1; sy <= qy + 1 && eroded; ++sy)
            for (int sx = qx - 1; sx <= qx + 1 && eroded; ++sx)
              eroded = !inGrid(c.x + sx, c.y + sy) || at(sx, sy, k);
          if (!eroded) continue;
          for (int py = qy - 1; py <= qy + 1; ++py)
            for (int px = qx - 1; px <= qx + 1; ++px)
              if (inGrid(c.x + px, c.y + py)) out[k].emplace_back(c.x + px, c.y + py);
        }
    }
  });
  for (const auto& perSeed : found)
    for (std::size_t k = 0; k < L; ++k)
      kept[k].insert(kept[k].end(), perSeed[k].begin(), perSeed[k].end());
  return kept;
}

}  // namespace probe::detail
