// Fuzzes the scenario TOML parser and validator. Any input must either give a scenario
// that passes validation or throw InputError; crashes, hangs and other exceptions are bugs.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "relay/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const skyrelay::Scenario s = skyrelay::parse_scenario(text, "fuzz.toml");
    skyrelay::validate_scenario(s);
    // A valid scenario must print and re-parse to the same TOML.
    const std::string printed = skyrelay::scenario_to_toml(s);
    const skyrelay::Scenario again = skyrelay::parse_scenario(printed, "fuzz-printed.toml");
    if (skyrelay::scenario_to_toml(again) != printed) __builtin_trap();
  } catch (const skyrelay::InputError&) {
  }
  return 0;
}
