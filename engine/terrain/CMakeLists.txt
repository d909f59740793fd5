# terrain: GDAL ingest, fusion, land-cover classes, synthetic terrain, stack I/O, rendering.
# OpenCV core is public because terrain/render.h hands out cv::Mat.
skyrelay_add_library(terrain
  PUBLIC_DEPS skyrelay::core opencv_core
  PRIVATE_DEPS GDAL::GDAL opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json spdlog::spdlog)
# Lets find_data_dir() and the class-table lookup fall back to this source tree.
target_compile_definitions(skyrelay_terrain PRIVATE SKYRELAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
