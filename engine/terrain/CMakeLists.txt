# terrain: GDAL ingest, fusion, land-cover classes, synthetic terrain, stack I/O, terrain.png.
# figure is public because terrain/render.h's options hold its HillshadeOptions; no
# terrain header includes OpenCV.
skyrelay_add_library(terrain
  PUBLIC_DEPS skyrelay::core skyrelay::figure
  PRIVATE_DEPS GDAL::GDAL PROJ::proj opencv_core opencv_imgproc nlohmann_json::nlohmann_json spdlog::spdlog)
# Lets find_data_dir() and the class-table lookup fall back to this source tree.
target_compile_definitions(skyrelay_terrain PRIVATE SKYRELAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
