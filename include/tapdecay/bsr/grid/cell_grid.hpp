// Uniform cell grids for 2D (x-z, the slot) and 3D (x-y-z) continuum fields (docs/bsr.md,
// "2D/3D kernel sums by FFT").
//
// A field is one value per cell, stored flat with the last axis fastest: 3D cell (i, j, k) at
// (i n_y + j) n_z + k, 2D cell (i, k) at i n_z + k; z (vertical) is always the last axis. Axes at
// or beyond dim hold one cell and are otherwise ignored. Cell centres x_a = origin_a + (i_a + 1/2)
// h_a. A density rho is mass per unit area (2D) or volume (3D); the mass of a cell is rho h^D.
//
// Each side of an axis is one of:
//   vacuum   - nothing beyond it (a free surface; the kernel sums see zeros there),
//   mirror   - a wall whose mirror images enter the sums: the image of cell j lies at the
//              reflected position, with the same density and the velocity's normal component
//              reversed (the wall treatment of the 1D mirror base, eulerian.hpp),
//   periodic - the grid repeats along the axis (both sides must be periodic).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>

namespace tapdecay::bsr::grid {

enum class Side { vacuum, mirror, periodic };

std::string_view to_string(Side s);

using Vec = std::array<double, 3>;

inline double norm(const Vec& s) {
  return std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
}

struct CellGrid {
  int dim = 3;                                // 2 (x, z) or 3 (x, y, z)
  std::array<std::size_t, 3> cells{1, 1, 1};  // per axis
  Vec spacing{1.0, 1.0, 1.0};                 // cell widths h_a, m
  Vec origin{0.0, 0.0, 0.0};                  // lower corner, m
  std::array<std::array<Side, 2>, 3> sides{{{Side::vacuum, Side::vacuum},
                                            {Side::vacuum, Side::vacuum},
                                            {Side::vacuum, Side::vacuum}}};  // [axis][lower, upper]

  std::size_t size() const { return cells[0] * cells[1] * cells[2]; }
  double cell_volume() const;  // h_x h_z (2D) or h_x h_y h_z (3D)
  double extent(int a) const { return static_cast<double>(cells[a]) * spacing[a]; }
  bool periodic(int a) const { return sides[a][0] == Side::periodic; }
  std::size_t flat(std::size_t i0, std::size_t i1, std::size_t i2) const {
    return (i0 * cells[1] + i1) * cells[2] + i2;
  }
  std::array<std::size_t, 3> index(std::size_t flat) const;
  Vec center(std::size_t flat) const;
  // The name of axis a ("x", "y", "z"; 2D: "x", "z").
  std::string_view axis_name(int a) const;
};

// A 2D slot grid (x, z) and a 3D box grid (x, y, z), origin 0; the sides as given, per axis.
CellGrid slot_grid(std::size_t nx, std::size_t nz, double hx, double hz,
                   std::array<Side, 2> x_sides, std::array<Side, 2> z_sides);
CellGrid box_grid(std::array<std::size_t, 3> cells, Vec spacing,
                  std::array<std::array<Side, 2>, 3> sides);

// K_a, the largest integer with K_a h_a < r: cells farther apart than K_a along axis a do not
// interact (0 for axes at or beyond dim).
std::array<long, 3> kernel_reach(const CellGrid& g, double radius);

// Throws InputError listing every problem: dim not 2 or 3; a used axis without cells, with a
// spacing not finite and > 0 or a spacing above r/2 (a grid too coarse for the kernel radius:
// at least two cells per radius); a non-finite origin; periodic on one side only; a periodic
// extent below 2 r (a cell would meet a neighbour through both sides); a mirror-walled extent
// below r (images of images); more than 2^24 cells per axis.
void validate(const CellGrid& g, double radius);

// The cell that an extended index e (per axis, possibly outside [0, n)) stands for: itself, its
// periodic copy, or its mirror image (reflected marks the axes reflected an odd number of times);
// exists is false beyond a vacuum side.
struct Image {
  bool exists = false;
  std::size_t cell = 0;
  std::array<bool, 3> reflected{false, false, false};
};
Image image_of(const CellGrid& g, const std::array<long, 3>& e);

}  // namespace tapdecay::bsr::grid
