# coverage: link evaluation (LOS + profile + propagation) and coverage rasters.
skyrelay_add_library(coverage
  PUBLIC_DEPS skyrelay::raycast skyrelay::propagation
  PRIVATE_DEPS GDAL::GDAL TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs)
