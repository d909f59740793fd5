# terrain: GDAL ingest, fusion, land-cover classes, synthetic terrain, stack I/O.
skyrelay_add_library(terrain
  PUBLIC_DEPS skyrelay::core
  PRIVATE_DEPS GDAL::GDAL opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json spdlog::spdlog)
