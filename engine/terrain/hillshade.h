#pragma once
// Analytic hillshade of a terrain stack's elevation band.
#include <cstdint>
#include <vector>

#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Light and vertical exaggeration of the hillshade under skyrelay's maps. Terrain,
/// coverage and CS-FUB figures all default to this one, so they are shaded alike.
struct HillshadeOptions {
  double azimuth_deg = 315.0;  ///< light from the north-west, clockwise from grid north
  double altitude_deg = 45.0;  ///< light elevation above the horizon
  double z_factor = 3.0;       ///< vertical exaggeration of the relief
};

/// Lambertian hillshade, one gray value (0-255) per cell, row-major like the stack.
/// Slopes come from Horn's 3x3 finite differences (edge cells replicate their
/// neighbours); the light comes from `azimuth_deg` (clockwise from grid north) at
/// `altitude_deg` above the horizon. Value = 255 * max(0, n . l) for the unit surface
/// normal n of (z_factor * z) and the unit light vector l, so flat ground reads
/// round(255 * sin(altitude)). Throws InputError for non-finite angles or z_factor.
std::vector<std::uint8_t> hillshade(const TerrainStack& stack, double azimuth_deg, double altitude_deg,
                                    double z_factor);
/// The same, with the light and exaggeration of `options`.
std::vector<std::uint8_t> hillshade(const TerrainStack& stack, const HillshadeOptions& options);

}  // namespace skyrelay
