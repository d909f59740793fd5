skyrelay_add_test_suite(skyrelay_terrain_tests LIBS skyrelay::terrain GDAL::GDAL)
