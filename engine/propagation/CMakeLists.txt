# propagation: pure path-loss / diffraction / link-budget maths. No Embree, no GDAL.
skyrelay_add_library(propagation PUBLIC_DEPS skyrelay::core PRIVATE_DEPS spdlog::spdlog)
