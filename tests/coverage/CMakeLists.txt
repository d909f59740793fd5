skyrelay_add_test_suite(skyrelay_coverage_tests LIBS skyrelay::coverage GDAL::GDAL)
