# relay: scenario, mobility, UAV kinematics, candidates, CS-FUB, simulator step.
skyrelay_add_library(relay
  PUBLIC_DEPS skyrelay::coverage
  PRIVATE_DEPS CGAL::CGAL tomlplusplus::tomlplusplus TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json spdlog::spdlog)
