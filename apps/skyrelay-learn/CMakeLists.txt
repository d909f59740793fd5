# skyrelay-learn: the learning commands (train), run by `skyrelay` through commands.h.
# The only program that links libtorch; the engine program and the front end never do.
add_executable(skyrelay-learn main.cpp cmd_train.cpp cmd_evaluate.cpp)
set_target_properties(skyrelay-learn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_features(skyrelay-learn PRIVATE cxx_std_20)
target_include_directories(skyrelay-learn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skyrelay-learn PRIVATE skyrelay_cli_common skyrelay::eval skyrelay::rl skyrelay::encoders nlohmann_json::nlohmann_json
  CLI11::CLI11 spdlog::spdlog skyrelay::warnings skyrelay::optimize)
add_dependencies(skyrelay skyrelay-learn)
# The experiment's figure and report script lives beside the program.
configure_file(experiment_report.py ${PROJECT_BINARY_DIR}/experiment_report.py COPYONLY)
