// Moved to vehicle/vehicle_channels.hpp with the rest of the vehicle-only code. This forwarding
// header stays while tools/loopsim/sweep.cpp, changed on another branch, still includes it here.
#pragma once

#include "vehicle/vehicle_channels.hpp"
