skyrelay_add_test_suite(skyrelay_relay_tests LIBS skyrelay::relay GDAL::GDAL nlohmann_json::nlohmann_json)
