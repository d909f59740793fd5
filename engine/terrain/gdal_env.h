#pragma once
// GDAL process set-up, owned by the terrain module so that apps need not include GDAL.

namespace skyrelay {

/// Registers GDAL's drivers once and silences GDAL's own error printing (skyrelay turns
/// GDAL failures into typed errors at each call site). GDAL's .aux.xml sidecars stay on,
/// so an input's georeferencing or nodata held in one is read; skyrelay's GeoTIFFs hold
/// all their metadata themselves and leave none. Safe to call many times.
void ensure_gdal_ready();

/// The last GDAL error message, or "" (for composing InputError messages).
const char* last_gdal_error();

}  // namespace skyrelay
