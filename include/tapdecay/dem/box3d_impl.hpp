// Every member definition of BoxScene (box3d.hpp), for the files that instantiate it with a
// contact law: src/dem/box3d.cpp for the default law, run.cpp for the other registered ones, and
// tests with laws of their own.
#pragma once

#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/box3d/broad_phase.hpp"
#include "tapdecay/dem/box3d/checkpoint.hpp"
#include "tapdecay/dem/box3d/flight.hpp"
#include "tapdecay/dem/box3d/forces.hpp"
#include "tapdecay/dem/box3d/packing.hpp"
#include "tapdecay/dem/box3d/state.hpp"
#include "tapdecay/dem/box3d/walls.hpp"
