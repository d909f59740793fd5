# skyrelay-learn: the learning commands (train), run by `skyrelay` through commands.h.
# The only program that links libtorch; the engine program and the front end never do.
add_executable(skyrelay-learn main.cpp cmd_train.cpp cmd_evaluate.cpp)
set_target_properties(skyrelay-learn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_features(skyrelay-learn PRIVATE cxx_std_20)
target_include_directories(skyrelay-learn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skyrelay-learn PRIVATE skyrelay_cli_common skyrelay::eval skyrelay::rl skyrelay::encoders nlohmann_json::nlohmann_json
  CLI11::CLI11 spdlog::spdlog skyrelay::warnings skyrelay::optimize)
add_dependencies(skyrelay skyrelay-learn)
# The experiment's figure and report script lives beside the program; its default
# interpreter is Debian's (with matplotlib), not whichever python3 comes first on PATH.
find_program(SKYRELAY_REPORT_PYTHON python3 HINTS /usr/bin NO_DEFAULT_PATH)
if(NOT SKYRELAY_REPORT_PYTHON)
  set(SKYRELAY_REPORT_PYTHON python3)
endif()
target_compile_definitions(skyrelay-learn PRIVATE SKYRELAY_REPORT_PYTHON="${SKYRELAY_REPORT_PYTHON}")
configure_file(experiment_report.py ${PROJECT_BINARY_DIR}/experiment_report.py COPYONLY)
