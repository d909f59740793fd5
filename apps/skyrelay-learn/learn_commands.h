#pragma once
// The command families of skyrelay-learn (commands.h rows with program skyrelay-learn).
#include <CLI/CLI.hpp>

namespace skyrelay::cli {

/// `skyrelay train` (cmd_train.cpp).
void add_train_commands(CLI::App& root);
/// `skyrelay evaluate` and `skyrelay experiment` (cmd_evaluate.cpp).
void add_evaluate_commands(CLI::App& root);

}  // namespace skyrelay::cli
