// `skyrelay scenario ...`: print a resolved scenario (show), export its users'
// trajectories (users).
#include <spdlog/spdlog.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "cli.h"
#include "relay/mobility.h"
#include "relay/scenario.h"
#include "relay/world.h"

namespace skyrelay::cli {
namespace {

/// Options of `scenario users`.
struct UsersCommandOptions {
  std::string scenario = kDefaultScenarioName;  ///< scenario file or built-in name
  std::uint64_t seed = 1;               ///< trajectory seed
  int steps = -1;                       ///< steps to generate; -1 = the scenario's T
  std::string out;                      ///< CSV output
  std::string geojson;                  ///< optional GeoJSON output
};

/// Options of `scenario show`.
struct ShowCommandOptions {
  std::string scenario = kDefaultScenarioName;  ///< scenario file or built-in name
  bool check_terrain = false;           ///< also load/prepare the terrain and validate on it
};

void add_show(CLI::App& parent) {
  auto o = std::make_shared<ShowCommandOptions>();
  CLI::App* cmd = parent.add_subcommand("show", "Print the resolved scenario (every field, defaults included) as TOML");
  cmd->add_option("scenario", o->scenario, "Scenario TOML file, or a built-in name (assets/scenarios/<name>.toml)");
  cmd->add_flag("--check-terrain", o->check_terrain,
                "Also load (or prepare, for stack = \"auto\") the terrain and validate the scenario on it");
  cmd->callback([o] {
    const Scenario s = load_scenario(find_scenario_file(o->scenario));
    if (o->check_terrain) {
      const TerrainStack t = resolve_scenario_terrain(s, progress());
      spdlog::info("scenario '{}': valid on terrain {} x {} cells ({})", s.name, t.grid.cols, t.grid.rows,
                   t.content_hash().substr(0, 12));
    }
    // The stack as the commands read it, so that the output works from any folder.
    Scenario shown = s;
    shown.terrain.stack = scenario_stack_anywhere(s);
    std::string text = scenario_to_toml(shown);
    // Optional keys have no default to print: name them, so that every key is listed.
    if (s.users.start_itm.empty())
      text += "\n# users.start_itm (unset: random starts, see users.start_radius_m) = [[E, N], ...], one per user\n";
    if (!s.uav.start_itm) text += "# uav.start_itm (unset: the region centre) = [E, N]\n";
    std::fputs(text.c_str(), stdout);
  });
}

void add_users(CLI::App& parent) {
  auto o = std::make_shared<UsersCommandOptions>();
  CLI::App* cmd = parent.add_subcommand(
      "users", "Generate the users' seeded random-waypoint trajectories over land and write them as CSV "
               "(t,time_s,user,e_m,n_m,z_m,lon_deg,lat_deg) and optionally GeoJSON");
  cmd->add_option("--scenario", o->scenario, "Scenario TOML file, or a built-in name");
  cmd->add_option("--seed", o->seed, "Trajectory seed")->check(trajectory_seed());
  cmd->add_option("--steps", o->steps, "Steps to generate (-1: the scenario's uav.steps)");
  cmd->add_option("--out", o->out, "CSV output file")->required();
  cmd->add_option("--geojson", o->geojson, "GeoJSON output file (WGS 84 LineStrings, one per user)");
  cmd->callback([o] {
    const Scenario s = load_scenario(find_scenario_file(o->scenario));
    validate_steps_option(o->steps);
    require_usable_outputs({{"--out", o->out}, {"--geojson", o->geojson}}, scenario_input_files(s));
    const TerrainStack t = resolve_scenario_terrain(s, progress());
    const UserTrajectories traj = generate_user_trajectories(s, t, o->seed, o->steps);
    write_users_csv(traj, t, o->out);
    if (!o->geojson.empty()) write_users_geojson(traj, t, o->geojson);
    spdlog::info("scenario '{}': {} users x {} steps (seed {}) -> {}{}", s.name, traj.users, traj.steps, o->seed,
                 o->out, o->geojson.empty() ? "" : ", " + o->geojson);
  });
}

}  // namespace

void add_scenario_commands(CLI::App& root) {
  CLI::App* scenario = add_family(root, "scenario");
  scenario->require_subcommand(1);
  add_show(*scenario);
  add_users(*scenario);
}

}  // namespace skyrelay::cli
