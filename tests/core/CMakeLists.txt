skyrelay_add_test_suite(skyrelay_core_tests LIBS skyrelay::core)
