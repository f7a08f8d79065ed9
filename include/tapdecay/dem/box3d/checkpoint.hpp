// BoxScene (box3d.hpp): its state for a checkpoint (core/snapshot.hpp). Every member that
// influences later steps is stored as it is, in the current (sorted) order: the particles, the
// accelerations of the last force evaluation, the positions at the last list build, the Verlet list
// itself with its pair slots and contact histories, the wall contacts and the linked cells. Nothing
// is rebuilt on restore, so the pair order, and with it every sum, is the uninterrupted run's,
// for any thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {

// Applies f(name, member) to every state-bearing member of a BoxScene (save and restore share it).
template <class Law>
template <class Self, class F>
void BoxScene<Law>::for_each_state(Self& self, F&& f) {
  f("x", self.x_), f("y", self.y_), f("z", self.z_);
  f("vx", self.vx_), f("vy", self.vy_), f("vz", self.vz_);
  f("ax", self.ax_), f("ay", self.ay_), f("az", self.az_);
  f("wx", self.wx_), f("wy", self.wy_), f("wz", self.wz_);
  f("alx", self.alx_), f("aly", self.aly_), f("alz", self.alz_);
  f("x0", self.x0_), f("y0", self.y0_), f("z0", self.z0_);
  f("id", self.id_), f("wall_touch", self.wall_touch_), f("wall_xi", self.wall_xi_);
  f("pi", self.pi_), f("pj", self.pj_), f("own", self.own_), f("in_begin", self.in_begin_);
  f("in", self.in_), f("touch", self.touch_), f("pair_slot", self.pf_);
  f("own_sum", self.own_sum_), f("own_torque", self.own_torque_);
  f("cell_start", self.cell_start_), f("cell_list", self.cell_list_);
  f("partial", self.partial_);
  f("ncx", self.ncx_), f("ncy", self.ncy_), f("ncz", self.ncz_);
  f("cwx", self.cwx_), f("cwy", self.cwy_), f("cwz", self.cwz_), f("zlo", self.zlo_);
  f("need_build", self.need_build_), f("relaxing", self.relaxing_), f("dt", self.dt_);
  f("builds", self.builds_);
}

template <class Law>
void BoxScene<Law>::save(core::Snapshot& s) const {
  s.put("scene.friction", has_friction);
  s.put("scene.n", x_.size());
  for_each_state(*this,
                 [&](const char* name, const auto& v) { s.put(std::string("scene.") + name, v); });
}

template <class Law>
void BoxScene<Law>::restore(const core::Snapshot& s) {
  bool friction = false;
  std::int64_t n = 0;
  s.get("scene.friction", friction), s.get("scene.n", n);
  if (friction != has_friction || n != static_cast<std::int64_t>(x_.size()))
    throw InputError({"checkpoint: the scene's state is of another scene or size"});
  for_each_state(*this, [&](const char* name, auto& v) { s.get(std::string("scene.") + name, v); });
}

}  // namespace tapdecay::dem
