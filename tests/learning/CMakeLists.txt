# Tests of learning/encoders and learning/rl (libtorch): one GoogleTest binary, plus the
# independent references: PyTorch for the CQL loss and its gradients, numpy's SVD for PCA.
# Every test process shares one small dataset (learning_fixtures.h): LearningData.fresh
# empties its folder first, so each ctest run generates it anew.
set(SKYRELAY_LEARNING_DATA ${CMAKE_CURRENT_BINARY_DIR}/shared-data)
add_test(NAME LearningData.fresh COMMAND ${CMAKE_COMMAND} -E rm -rf ${SKYRELAY_LEARNING_DATA})
set_tests_properties(LearningData.fresh PROPERTIES FIXTURES_SETUP learning_data LABELS skyrelay_learning_tests)
skyrelay_add_test_suite(skyrelay_learning_tests LIBS skyrelay::eval skyrelay::rl skyrelay::encoders skyrelay::dataset
  PROPERTIES FIXTURES_REQUIRED learning_data ENVIRONMENT SKYRELAY_LEARNING_DATA=${SKYRELAY_LEARNING_DATA})
# The experiment test draws the figures with Debian's Python (matplotlib).
target_compile_definitions(skyrelay_learning_tests PRIVATE SKYRELAY_TEST_PYTHON="${SKYRELAY_DEBIAN_PYTHON}")

# Writes a CQL loss case (weights, batch, loss, gradients) or a PCA case for the Python check.
add_executable(skyrelay_learning_case tools/learning_case.cpp)
target_compile_features(skyrelay_learning_case PRIVATE cxx_std_20)
target_link_libraries(skyrelay_learning_case PRIVATE skyrelay::rl skyrelay::encoders nlohmann_json::nlohmann_json
                      skyrelay::warnings skyrelay::optimize)

find_program(SKYRELAY_DEBIAN_PYTHON python3 HINTS /usr/bin NO_DEFAULT_PATH)
if(SKYRELAY_DEBIAN_PYTHON)
  foreach(mode cql-huber cql-mse pca)
    add_test(NAME LearningReference.${mode}
             COMMAND ${SKYRELAY_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_against_pytorch.py
                     --tool $<TARGET_FILE:skyrelay_learning_case> --mode ${mode})
    set_tests_properties(LearningReference.${mode} PROPERTIES LABELS skyrelay_learning_tests TIMEOUT 120)
  endforeach()
  add_test(NAME ExperimentClaims.TimeToFeasibleNeedsSeedsAndReachedShares
           COMMAND ${SKYRELAY_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_experiment_claims.py
                   ${PROJECT_SOURCE_DIR}/apps/skyrelay-learn)
  set_tests_properties(ExperimentClaims.TimeToFeasibleNeedsSeedsAndReachedShares PROPERTIES TIMEOUT 60)
endif()
