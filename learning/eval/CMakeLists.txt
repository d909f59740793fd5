# eval: the paper's metrics (plain C++), the evaluator (policies in the simulator, exact
# CS-FUB, held-out episodes) and the experiment (grid of runs, shards, collect). Builds on
# rl for trained runs; includes no torch header itself.
skyrelay_add_library(eval
  PUBLIC_DEPS skyrelay::rl skyrelay::dataset skyrelay::relay
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
