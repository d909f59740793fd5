# raycast: Embree LOS against exact answers, analytic physics, an independent exact
# triangle walk and GDAL's viewshed.
skyrelay_add_test_suite(skyrelay_raycast_tests LIBS skyrelay::raycast GDAL::GDAL TBB::tbb)
