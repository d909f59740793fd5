# End-to-end tests of the skyrelay binary: the bad-input matrix (ERRORS.md), crash safety
# and determinism. Links no libtorch.
skyrelay_add_test_suite(skyrelay_cli_tests LIBS skyrelay::terrain GDAL::GDAL)
