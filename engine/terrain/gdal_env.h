#pragma once
// GDAL process set-up, owned by the terrain module so that apps need not include GDAL.

namespace skyrelay {

/// Registers GDAL's drivers once, silences GDAL's own error printing (skyrelay turns
/// GDAL failures into typed errors at each call site), and disables .aux.xml sidecars
/// so outputs are single self-describing files. Safe to call many times.
void ensure_gdal_ready();

/// The last GDAL error message, or "" (for composing InputError messages).
const char* last_gdal_error();

}  // namespace skyrelay
