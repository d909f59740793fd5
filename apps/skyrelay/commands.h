#pragma once
// The command families of `skyrelay`, once: the name a user types, the program beside
// `skyrelay` that runs it, and its one-line summary. The `skyrelay` front end (front.cpp)
// reads this table to dispatch, as git does for its subcommands; each program registers
// its families with these summaries.
//
// Engine commands run in `skyrelay-engine`, which never links libtorch. The learning
// commands (train, evaluate, experiment) run in `skyrelay-learn`, the learning
// build: adding a row here with that program is all the front end needs.
#include <array>
#include <string_view>

namespace skyrelay::cli {

struct CommandFamily {
  std::string_view name;     ///< first word after `skyrelay`
  std::string_view program;  ///< executable beside `skyrelay` that runs it
  std::string_view summary;  ///< one line for --help
};

inline constexpr std::string_view kEngineProgram = "skyrelay-engine";
inline constexpr std::string_view kLearnProgram = "skyrelay-learn";

inline constexpr std::array kCommandFamilies = {
    CommandFamily{"terrain", kEngineProgram, "Terrain stack: prepare from source rasters, inspect, synthesise"},
    CommandFamily{"coverage", kEngineProgram,
                  "RSSI raster from one transmitter to a receiver above every cell of a terrain stack"},
    CommandFamily{"scenario", kEngineProgram, "Relay scenarios: show the resolved config, export user trajectories"},
    CommandFamily{"csfub", kEngineProgram,
                  "Candidate-set feasibility upper bound (CS-FUB): precompute, run, breakdown, tightness"},
    CommandFamily{"dataset", kEngineProgram,
                  "Offline-RL dataset: behaviour-policy episodes with CS-FUB-normalised rewards, as D4RL-style HDF5"},
    CommandFamily{"demo", kEngineProgram,
                  "Run the main job on the default data: terrain stack, a UAV coverage raster, the CS-FUB cache and "
                  "one episode of N*(t) with its map figure"},
    CommandFamily{"bench", kEngineProgram,
                  "Measure this machine: LOS against bare Embree and gdal_viewshed, RSSI rasters per model, CS-FUB "
                  "precompute and steps; one table (and --json)"},
    CommandFamily{"train", kLearnProgram,
                  "Offline RL: fit a representation (raw, PCA, AE, VAE) on a dataset, then train discrete CQL on it"},
    CommandFamily{"evaluate", kLearnProgram,
                  "Run a trained policy or a baseline in the simulator on held-out episodes: served users, "
                  "CS-FUB-normalised return, optimality gap, time-to-feasible"},
    CommandFamily{"experiment", kLearnProgram,
                  "The full experiment: dataset, every representation x latent size x seed trained and evaluated, "
                  "CSVs with bootstrap CIs, figures and REPORT.md"},
};

/// The family named `name`, or nullptr.
constexpr const CommandFamily* find_family(std::string_view name) {
  for (const CommandFamily& f : kCommandFamilies)
    if (f.name == name) return &f;
  return nullptr;
}

}  // namespace skyrelay::cli
