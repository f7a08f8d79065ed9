// Cell grids for 2D/3D fields (include/tapdecay/bsr/grid/cell_grid.hpp).
#include "tapdecay/bsr/grid/cell_grid.hpp"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr::grid {

std::string_view to_string(Side s) {
  switch (s) {
    case Side::vacuum:
      return "vacuum";
    case Side::mirror:
      return "mirror";
    default:
      return "periodic";
  }
}

double CellGrid::cell_volume() const {
  double v = 1.0;
  for (int a = 0; a < dim; ++a) v *= spacing[a];
  return v;
}

std::array<std::size_t, 3> CellGrid::index(std::size_t flat) const {
  std::array<std::size_t, 3> i{};
  i[2] = flat % cells[2];
  flat /= cells[2];
  i[1] = flat % cells[1];
  i[0] = flat / cells[1];
  return i;
}

Vec CellGrid::center(std::size_t flat) const {
  const std::array<std::size_t, 3> i = index(flat);
  Vec x{0.0, 0.0, 0.0};
  for (int a = 0; a < dim; ++a) x[a] = origin[a] + (static_cast<double>(i[a]) + 0.5) * spacing[a];
  return x;
}

std::string_view CellGrid::axis_name(int a) const {
  if (dim == 2) return a == 0 ? "x" : "z";
  return a == 0 ? "x" : (a == 1 ? "y" : "z");
}

CellGrid slot_grid(std::size_t nx, std::size_t nz, double hx, double hz,
                   std::array<Side, 2> x_sides, std::array<Side, 2> z_sides) {
  CellGrid g;
  g.dim = 2;
  g.cells = {nx, nz, 1};
  g.spacing = {hx, hz, 1.0};
  g.sides = {{x_sides, z_sides, {Side::periodic, Side::periodic}}};
  return g;
}

CellGrid box_grid(std::array<std::size_t, 3> cells, Vec spacing,
                  std::array<std::array<Side, 2>, 3> sides) {
  CellGrid g;
  g.dim = 3;
  g.cells = cells;
  g.spacing = spacing;
  g.sides = sides;
  return g;
}

std::array<long, 3> kernel_reach(const CellGrid& g, double radius) {
  std::array<long, 3> k{0, 0, 0};
  for (int a = 0; a < g.dim; ++a) {
    long j = 0;
    while (static_cast<double>(j + 1) * g.spacing[a] < radius) ++j;
    k[a] = j;
  }
  return k;
}

void validate(const CellGrid& g, double radius) {
  std::vector<std::string> p;
  auto add = [&](const std::string& s) { p.push_back("cell grid: " + s); };
  if (g.dim != 2 && g.dim != 3) {
    add("dim = " + std::to_string(g.dim) + " must be 2 or 3");
    throw InputError(p);
  }
  if (!(std::isfinite(radius) && radius > 0.0)) {
    add("kernel radius = " + std::to_string(radius) + " m must be finite and > 0");
    throw InputError(p);
  }
  for (int a = 0; a < g.dim; ++a) {
    std::ostringstream axis;
    axis << g.axis_name(a);
    const std::string n = axis.str();
    const double h = g.spacing[a];
    if (g.cells[a] < 1 || g.cells[a] > (std::size_t{1} << 24))
      add("cells[" + n + "] = " + std::to_string(g.cells[a]) + " must be in [1, 2^24]");
    if (!(std::isfinite(h) && h > 0.0)) {
      add("spacing[" + n + "] = " + std::to_string(h) + " m must be finite and > 0");
      continue;
    }
    if (h > 0.5 * radius) {
      std::ostringstream s;
      s << "spacing[" << n << "] = " << h << " m is too coarse for the kernel radius r = " << radius
        << " m (at most r/2 = " << 0.5 * radius << " m: two cells per radius)";
      add(s.str());
    }
    if (!std::isfinite(g.origin[a])) add("origin[" + n + "] must be finite");
    const bool lo = g.sides[a][0] == Side::periodic, hi = g.sides[a][1] == Side::periodic;
    if (lo != hi) add("sides[" + n + "]: periodic on one side only (both or neither)");
    std::ostringstream s;
    if (lo && hi && g.extent(a) < 2.0 * radius)
      s << "extent[" << n << "] = " << g.extent(a)
        << " m of a periodic axis is below 2 r = " << 2.0 * radius
        << " m (the box is smaller than the kernel support)";
    const bool mirror = g.sides[a][0] == Side::mirror || g.sides[a][1] == Side::mirror;
    if (mirror && g.extent(a) < radius)
      s << "extent[" << n << "] = " << g.extent(a)
        << " m between mirror walls is below r = " << radius
        << " m (the box is smaller than the kernel support)";
    if (!s.str().empty()) add(s.str());
  }
  if (!p.empty()) throw InputError(p);
}

Image image_of(const CellGrid& g, const std::array<long, 3>& e) {
  Image im;
  std::array<std::size_t, 3> i{0, 0, 0};
  for (int a = 0; a < g.dim; ++a) {
    const long n = static_cast<long>(g.cells[a]);
    long j = e[a];
    if (g.periodic(a)) {
      j = ((j % n) + n) % n;
    } else if (j < 0 || j >= n) {
      if (g.sides[a][j < 0 ? 0 : 1] != Side::mirror) return im;
      j = j < 0 ? -1 - j : 2 * n - 1 - j;  // reflected about the wall face
      if (j < 0 || j >= n) return im;      // an image of an image: refused by validate()
      im.reflected[a] = true;
    }
    i[a] = static_cast<std::size_t>(j);
  }
  im.exists = true;
  im.cell = g.flat(i[0], i[1], i[2]);
  return im;
}

}  // namespace tapdecay::bsr::grid
