// The definitions of LagrangianColumn's members (lagrangian.hpp), in a header so that a kernel
// defined outside src/ can be instantiated (bsr/registry.hpp); src/bsr/lagrangian.cpp instantiates
// the built-in kernels.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>

#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian.hpp"

namespace tapdecay::bsr {

template <class K>
LagrangianColumn<K>::LagrangianColumn(K kernel, WallKernel wall, std::size_t nodes,
                                      double total_mass, double gravity, BaseTreatment base)
    : kernel_(std::move(kernel)),
      wall_(std::move(wall)),
      n_(nodes),
      m_(total_mass / static_cast<double>(nodes)),
      g_(gravity),
      radius_(kernel_.capabilities().radius),
      base_(base),
      rho_(nodes) {}

template <class K>
void LagrangianColumn<K>::smoothed_density(BaseMotion base, std::span<const double> y,
                                           std::vector<double>& rho) const {
  // rho_bar_i = sum_j m_j W(z_i - z_j), the node itself included (W(0) m_i); with the mirror base
  // also the images, sum_j m_j W(z_i + z_j - 2 z_b).
  if constexpr (K::kind == KernelKind::density) {
    for (std::size_t i = 0; i < n_; ++i) rho[i] = m_ * kernel_.weight(0.0);
    if (base_ == BaseTreatment::mirror)
      for (std::size_t i = 0; i < n_ && y[2 * i] - base.position < radius_; ++i)
        for (std::size_t j = 0; j < n_; ++j) {
          const double s = y[2 * i] + y[2 * j] - 2.0 * base.position;
          if (s >= radius_) break;
          rho[i] += m_ * kernel_.weight(s);
        }
    for (std::size_t i = 0; i < n_; ++i) {
      for (std::size_t j = i + 1; j < n_; ++j) {
        const double s = y[2 * j] - y[2 * i];
        if (s >= radius_) break;
        const double w = m_ * kernel_.weight(s);
        rho[i] += w;
        rho[j] += w;
      }
    }
  } else {
    (void)base;
    (void)y;
    (void)rho;
  }
}

template <class K>
int LagrangianColumn<K>::rhs(BaseMotion base, std::span<const double> y,
                             std::span<double> ydot) const {
  for (std::size_t i = 0; i + 1 < n_; ++i)
    if (!(y[2 * i + 2] >= y[2 * i])) {
      std::ostringstream why;
      why << "nodes " << i << " and " << i + 1 << " crossed (z = " << y[2 * i] << ", "
          << y[2 * i + 2] << " m)";
      failure_ = why.str();
      return 1;
    }
  constexpr bool density = K::kind == KernelKind::density;
  const bool mirror = base_ == BaseTreatment::mirror;
  // With the mirror base a node must stay above it: its image's push vanishes as the two meet
  // (W'(0) = 0), and below the base the image would pull it further down.
  if (mirror && !(y[0] > base.position)) {
    std::ostringstream why;
    why << "node 0 reached the mirror base (z = " << y[0] << " m, z_b = " << base.position << " m)";
    failure_ = why.str();
    return 1;
  }
  if constexpr (density) smoothed_density(base, y, rho_);
  for (std::size_t i = 0; i < n_; ++i) {
    ydot[2 * i] = y[2 * i + 1];
    ydot[2 * i + 1] =
        -g_ + (mirror ? 0.0 : wall_.theta(y[2 * i] - base.position, y[2 * i + 1] - base.velocity));
  }
  // The base as a mirror: node i and the image of node j (at 2 z_b - z_j, velocity 2 v_b - u_j,
  // the same rho_bar); the reaction goes into the base.
  if (mirror)
    for (std::size_t i = 0; i < n_ && y[2 * i] - base.position < radius_; ++i)
      for (std::size_t j = 0; j < n_; ++j) {
        const double s = y[2 * i] + y[2 * j] - 2.0 * base.position;  // z_i - z_image > 0
        if (s >= radius_) break;
        const double w = y[2 * i + 1] + y[2 * j + 1] - 2.0 * base.velocity;
        double th;
        if constexpr (density)
          th = kernel_.theta(s, w, rho_[i], rho_[j]);
        else
          th = s > 0.0 ? kernel_.theta(s, w, 0.0, 0.0) : 0.0;
        ydot[2 * i + 1] += m_ * th;
      }
  // Pairs within the support, each once: Theta_ij = -Theta_ji (Newton's third law, equal masses).
  for (std::size_t i = 0; i < n_; ++i) {
    for (std::size_t j = i + 1; j < n_; ++j) {
      const double s = y[2 * i] - y[2 * j];  // z_i - z_j < 0
      if (-s >= radius_) break;
      const double w = y[2 * i + 1] - y[2 * j + 1];
      double th;
      if constexpr (density)
        th = kernel_.theta(s, w, rho_[i], rho_[j]);
      else
        th = kernel_.theta(s, w, 0.0, 0.0);
      ydot[2 * i + 1] += m_ * th;
      ydot[2 * j + 1] -= m_ * th;
    }
  }
  return 0;
}

template <class K>
NodeEnergies LagrangianColumn<K>::energies(BaseMotion base, std::span<const double> y) const {
  NodeEnergies e;
  for (std::size_t i = 0; i < n_; ++i) {
    const double z = y[2 * i], u = y[2 * i + 1];
    e.kinetic += 0.5 * m_ * u * u;
    e.gravitational += m_ * g_ * z;
    if (base_ == BaseTreatment::wall_kernel) e.wall += m_ * wall_.potential(z - base.position);
  }
  if constexpr (K::kind == KernelKind::density) {
    smoothed_density(base, y, rho_);
    for (std::size_t i = 0; i < n_; ++i) e.interaction += m_ * kernel_.internal_energy(rho_[i]);
  } else {
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = i + 1; j < n_; ++j) {
        const double s = y[2 * j] - y[2 * i];
        if (s >= radius_) break;
        e.interaction += m_ * m_ * kernel_.pair_potential(s);
      }
    // With the mirror base, half the energy of every node-image pair (the images' half is the
    // mirror system's): its gradient is the image force of rhs().
    if (base_ == BaseTreatment::mirror)
      for (std::size_t i = 0; i < n_; ++i)
        for (std::size_t j = 0; j < n_; ++j) {
          const double s = y[2 * i] + y[2 * j] - 2.0 * base.position;
          if (s >= radius_) break;
          if (s > 0.0) e.interaction += 0.5 * m_ * m_ * kernel_.pair_potential(s);
        }
  }
  return e;
}

template <class K>
double LagrangianColumn<K>::power(BaseMotion base, std::span<const double> y) const {
  if (base_ == BaseTreatment::mirror) return std::nan("");
  constexpr bool density = K::kind == KernelKind::density;
  if constexpr (density) smoothed_density(base, y, rho_);
  double p = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    const double h = y[2 * i] - base.position, u = y[2 * i + 1];
    p += m_ * (u * wall_.theta_viscous(h, u - base.velocity) +
               base.velocity * wall_.theta_conservative(h));
    for (std::size_t j = i + 1; j < n_; ++j) {
      const double s = y[2 * i] - y[2 * j];
      if (-s >= radius_) break;
      const double w = u - y[2 * j + 1];
      if constexpr (density)
        p += m_ * m_ * w * kernel_.theta_viscous(s, w, rho_[i], rho_[j]);
      else
        p += m_ * m_ * w * kernel_.theta_viscous(s, w, 0.0, 0.0);
    }
  }
  return p;
}

template <class K>
long LagrangianColumn<K>::band(std::span<const double> y) const {
  std::size_t k = 1;
  for (std::size_t i = 0; i < n_; ++i) {
    std::size_t j = i + 1;
    while (j < n_ && y[2 * j] - y[2 * i] < radius_) ++j;
    k = std::max(k, j - 1 - i);
  }
  const std::size_t reach = K::kind == KernelKind::density ? 2 * k : k;
  return static_cast<long>(std::min(2 * reach + 1, 2 * n_ - 1));
}

}  // namespace tapdecay::bsr
