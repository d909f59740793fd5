#pragma once
// The real Ireland terrain stack (default grid, 400 m), prepared once per process
// through the terrain module and cached on disk between runs.
#include "terrain/terrain_stack.h"

namespace skyrelay::test {

/// The prepared stack, or nullptr if the Ireland data folder is not reachable.
const TerrainStack* ireland_stack();

}  // namespace skyrelay::test
