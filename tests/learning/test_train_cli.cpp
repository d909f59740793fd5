// `skyrelay train` end to end: a run, an interrupted run resumed (bit for bit the
// uninterrupted one), the learned policy, and every bad input of ERRORS.md ("Training").
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "dataset/hdf5_file.h"
#include "encoders/checkpoint.h"
#include "encoders/encoder.h"
#include "encoders/offline_data.h"
#include "learning_fixtures.h"
#include "rl/learned_policy.h"
#include "rl/train.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;


std::string train_args(const fs::path& out, const std::string& extra, int steps = 300) {
  return "--no-progress --threads 1 train --data " + small_dataset().string() + " --out " + out.string() +
         " --repr pca --latent 16 --steps " + std::to_string(steps) + " --log-interval 50 --checkpoint-interval 100 --seed 4 " + extra;
}

TEST(TrainCli, ResumedRunEqualsTheUninterruptedRun) {
  TempDir dir;
  const CommandResult full = run_skyrelay(train_args(dir / "full", ""));
  ASSERT_EQ(full.exit_code, 0) << full.output;
  const CommandResult part = run_skyrelay(train_args(dir / "part", "--stop-after-steps 130"));
  ASSERT_EQ(part.exit_code, 0) << part.output;
  EXPECT_NE(part.output.find("stopped at step 130 of 300"), std::string::npos) << part.output;
  {
    // Evaluating the unfinished run says so, and eval.json records how far it trained.
    const CommandResult ev = run_skyrelay("--no-progress --threads 1 evaluate --run " + (dir / "part").string() +
                                          " --episodes 1 --steps 3 --out " + (dir / "part_eval.json").string());
    ASSERT_EQ(ev.exit_code, 0) << ev.output;
    EXPECT_NE(ev.output.find("stopped at CQL step 130 of 300"), std::string::npos) << ev.output;
    EXPECT_TRUE(std::regex_search(read_file_bytes(dir / "part_eval.json"), std::regex("\"trained_steps\": *130\\b")));
    // Without --seed the episodes are drawn from the run's training seed; --seed 0 is a seed like any other.
    EXPECT_TRUE(std::regex_search(read_file_bytes(dir / "part_eval.json"), std::regex("\"eval_seed\": *4\\b")));
    const CommandResult ev0 = run_skyrelay("--no-progress --threads 1 evaluate --run " + (dir / "part").string() +
                                           " --episodes 1 --steps 3 --seed 0 --out " + (dir / "eval0.json").string());
    ASSERT_EQ(ev0.exit_code, 0) << ev0.output;
    EXPECT_TRUE(std::regex_search(read_file_bytes(dir / "eval0.json"), std::regex("\"eval_seed\": *0\\b")));
  }
  EXPECT_EQ(rl::LearnedPolicy(dir / "full").trained_steps(), 300);
  // A log damaged while the run was stopped (a row cut short, an edited row, one of a step
  // beyond the checkpoint) comes back as the uninterrupted run's log.
  std::ofstream(dir / "part" / "train.csv", std::ios::app) << "abc,1,2,3,4,5\n100,0.5,0.25\n140,1,1,1,1,1\n";
  const CommandResult rest = run_skyrelay("--no-progress --threads 1 train --resume " + (dir / "part").string());
  ASSERT_EQ(rest.exit_code, 0) << rest.output;
  EXPECT_NE(rest.output.find("resuming at step 130"), std::string::npos) << rest.output;
  EXPECT_NE(rest.output.find("reusing the encoded dataset"), std::string::npos) << rest.output;
  EXPECT_NE(rest.output.find("train.csv: dropped 2 malformed or out-of-order rows"), std::string::npos) << rest.output;

  const std::string csv = read_file_bytes(dir / "full" / "train.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7) << csv;  // header + steps 50..300
  EXPECT_EQ(read_file_bytes(dir / "part" / "train.csv"), csv);
  const auto a = encoders::Checkpoint::read(dir / "full" / "cql.ckpt", "cql", rl::kCqlFormatVersion);
  const auto b = encoders::Checkpoint::read(dir / "part" / "cql.ckpt", "cql", rl::kCqlFormatVersion);
  for (const char* name :
       {"online/hidden0.weight", "online/out.bias", "target/hidden1.weight", "adam/exp_avg", "adam/exp_avg_sq"})
    EXPECT_EQ(a.floats(name, a.shape(name)), b.floats(name, b.shape(name))) << name;
  EXPECT_EQ(a.meta("rng_state"), b.meta("rng_state"));
  // The resolved config, readable by the field-table reader.
  const rl::TrainConfig c = rl::load_run_config(dir / "full");
  EXPECT_EQ(c.steps, 300);
  EXPECT_EQ(c.encoder.repr, "pca");
  EXPECT_EQ(c.cql.alpha, 0.5);
  // A bad value read back from a run's config.toml names the file, the key and the value.
  fs::create_directories(dir / "edited");
  {
    std::string text = read_file_bytes(dir / "full" / "config.toml");
    const auto at = text.find("alpha = ");
    ASSERT_NE(at, std::string::npos) << text;
    text.replace(at, text.find('\n', at) - at, "alpha = -1.0000001");
    std::ofstream(dir / "edited" / "config.toml") << text;
  }
  try {
    (void)rl::load_run_config(dir / "edited");
    ADD_FAILURE() << "a negative alpha was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("config.toml: --alpha (cql.alpha) -1.0000001: expected"), std::string::npos)
        << e.what();
  }

  // The run as a Policy.
  rl::LearnedPolicy policy(dir / "full");
  const encoders::OfflineData d = encoders::read_offline_data(small_dataset());
  std::vector<float> row(d.observations.cols);
  d.observations.rows_to_float(5, 1, row.data());
  const int act = policy.act(row);
  EXPECT_GE(act, 0);
  EXPECT_LT(act, 27);
  EXPECT_EQ(policy.act(row), act);
  row.pop_back();
  EXPECT_THROW(policy.act(row), InputError);
  // evaluate --data: a dataset of the same dimension but another layout is refused.
  EXPECT_NO_THROW(policy.check_dataset(d.info));
  dataset::DatasetInfo other = d.info;
  other.layout_json += " ";
  try {
    policy.check_dataset(other);
    ADD_FAILURE() << "no error for another observation layout";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another observation layout"), std::string::npos) << e.what();
  }
  {  // and by the command, before it opens the world: exit 2, one line, no output
    const fs::path moved = dir / "other-layout.h5";
    fs::copy_file(small_dataset(), moved);
    dataset::h5::File::open(moved, true).set_string_attr("observation_layout", d.info.layout_json + " ");
    const CommandResult ev = run_skyrelay("--no-progress evaluate --run " + (dir / "full").string() + " --data " +
                                          moved.string() + " --episodes 1 --steps 5 --out " + (dir / "e.json").string());
    EXPECT_EQ(ev.exit_code, 2) << ev.output;
    EXPECT_NE(ev.output.find("another observation layout"), std::string::npos) << ev.output;
    EXPECT_FALSE(fs::exists(dir / "e.json"));
  }
  // A resume with a larger --steps goes on to it and records it, so a later --resume
  // continues to the same end.
  const CommandResult more = run_skyrelay("--no-progress --threads 1 train --resume " + (dir / "part").string() +
                                          " --steps 400 --stop-after-steps 350");
  ASSERT_EQ(more.exit_code, 0) << more.output;
  EXPECT_EQ(rl::load_run_config(dir / "part").steps, 400);
  const CommandResult last = run_skyrelay("--no-progress --threads 1 train --resume " + (dir / "part").string());
  ASSERT_EQ(last.exit_code, 0) << last.output;
  EXPECT_NE(last.output.find("resuming at step 350"), std::string::npos) << last.output;
  EXPECT_EQ(encoders::Checkpoint::read(dir / "part" / "cql.ckpt", "cql", rl::kCqlFormatVersion).meta("steps"), "400");
}

TEST(TrainCli, RawRunUsesTheFullObservation) {
  TempDir dir;
  const CommandResult r = run_skyrelay("--no-progress train --data " + small_dataset().string() + " --out " +
                                       (dir / "raw").string() + " --repr raw --steps 20 --log-interval 10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("state dim 5136"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "raw" / "encoded.ckpt"));
  // The policy's Q-values are the network's on the standardised observation rounded to
  // float16, the values it trained on, not on the float32 standardisation.
  rl::LearnedPolicy policy(dir / "raw");
  const encoders::OfflineData d = encoders::read_offline_data(small_dataset());
  const std::size_t dim = d.observations.cols;
  std::vector<float> row(dim), z(dim), z16(dim);
  std::vector<std::uint16_t> halves(dim);
  d.observations.rows_to_float(7, 1, row.data());
  encoders::load_encoder(dir / "raw" / "encoder.ckpt")->encode(row.data(), 1, z.data());
  encoders::floats_to_halves(z.data(), dim, halves.data());
  encoders::halves_to_floats(halves.data(), dim, z16.data());
  rl::DiscreteCql cql(rl::load_run_config(dir / "raw").cql, dim, 0);
  cql.load_state(encoders::Checkpoint::read(dir / "raw" / "cql.ckpt", "cql", rl::kCqlFormatVersion));
  std::array<float, rl::kActionCount> q16{}, q32{};
  cql.q_values(z16.data(), 1, q16.data());
  cql.q_values(z.data(), 1, q32.data());
  EXPECT_EQ(policy.q_values(row), q16);
  EXPECT_NE(q16, q32);  // the rounding reaches the Q-values, so the first check can fail
}

struct Case {
  std::string name, args, pattern;
};

TEST(TrainCli, BadInputFailsCleanly) {
  TempDir dir;
  const std::string data = small_dataset().string();
  // A finished run, a truncated copy of its checkpoint, a dataset of another dimension
  // and one of another format version.
  ASSERT_EQ(run_skyrelay(train_args(dir / "good", "", 10)).exit_code, 0);
  fs::create_directories(dir / "trunc");
  for (const char* f : {"config.toml", "encoder.ckpt", "encoded.ckpt", "cql.ckpt"})
    fs::copy_file(dir / "good" / f, dir / "trunc" / f);
  fs::resize_file(dir / "trunc" / "cql.ckpt", fs::file_size(dir / "trunc" / "cql.ckpt") / 2);
  // A stopped run whose config.toml was edited since (a CQL setting the checkpoint fixes).
  fs::create_directories(dir / "edited");
  for (const char* f : {"encoder.ckpt", "encoded.ckpt", "cql.ckpt"}) fs::copy_file(dir / "good" / f, dir / "edited" / f);
  {
    std::string text = read_file_bytes(dir / "good" / "config.toml");
    const auto at = text.find("hidden_layers = 2");
    ASSERT_NE(at, std::string::npos) << text;
    text.replace(at, 17, "hidden_layers = 3");
    std::ofstream(dir / "edited" / "config.toml") << text;
  }
  const fs::path& base = learning_dir();
  const CommandResult small = run_skyrelay("--no-progress -q dataset --scenario " + (base / "synth.toml").string() +
                                           " --transitions 100 --episode-steps 50 --window-cells 16 --obs-cache " +
                                           (dir / "w16.obscache").string() + " --out " + (dir / "w16.h5").string());
  ASSERT_EQ(small.exit_code, 0) << small.output;
  {
    // Another format version: a copy with the attribute rewritten.
    fs::copy_file(data, dir / "v99.h5");
    auto f = dataset::h5::File::open(dir / "v99.h5", true);
    f.set_int_attr("format_version", 99);
    f.close();
  }
  // A raw encoder fitted on the dataset, and a copy of the dataset in which one row holds
  // a value that this encoder standardises beyond float16's range (a row the fitting
  // sample missed, as with --fit-rows): the feature with the smallest spread, set to
  // float16's largest value on the side away from its mean.
  const std::size_t bad_row = 3;
  std::size_t bad_feature = 0;
  {
    const encoders::OfflineData d = encoders::read_offline_data(data);
    const std::size_t dim = d.info.observation_dim;
    encoders::EncoderConfig ec;
    ec.repr = "raw";
    const auto raw = encoders::make_encoder(ec, dim, 1);
    raw->fit(d.observations, nullptr);
    const Provenance stamp = encoders::dataset_stamp(d.info);
    raw->set_origin({d.info.layout_json, stamp.key(), stamp.json()});
    raw->save(dir / "raw.ckpt");
    std::vector<float> zeros(dim, 0.f), ones(dim, 1.f), z0(dim), z1(dim);
    raw->encode(zeros.data(), 1, z0.data());
    raw->encode(ones.data(), 1, z1.data());  // z1 - z0 = 1 / scale per feature
    for (std::size_t j = 0; j < dim; ++j)
      if (z1[j] - z0[j] > z1[bad_feature] - z0[bad_feature]) bad_feature = j;
    const float inv = z1[bad_feature] - z0[bad_feature];
    const float x = z0[bad_feature] < 0.f ? 65504.f : -65504.f;  // away from the mean
    const float z = z0[bad_feature] + x * inv;
    ASSERT_GT(std::abs(z), 65520.f) << "no feature standardises beyond float16's range";
    fs::copy_file(data, dir / "wide.h5");
    auto f = dataset::h5::File::open(dir / "wide.h5", true);
    const dataset::h5::Id f16 = dataset::h5::float16_type();
    auto obs = dataset::h5::Column::open(f, dataset::h5::ColumnSpec{"observations", f16.get(), {dim}, 1, 0});
    std::vector<std::uint16_t> row(dim);
    obs.read_rows(bad_row, 1, f16.get(), row.data());
    encoders::floats_to_halves(&x, 1, &row[bad_feature]);
    obs.write_rows(bad_row, 1, row.data());
    f.close();
  }
  {
    // NaN in a copy's rewards, and in another copy's observations (row 2, feature 9).
    const std::size_t dim = encoders::read_offline_data(data).info.observation_dim;
    fs::copy_file(data, dir / "nan_reward.h5");
    auto f = dataset::h5::File::open(dir / "nan_reward.h5", true);
    auto rewards = dataset::h5::Column::open(f, dataset::h5::ColumnSpec{"rewards", H5T_IEEE_F32LE, {}, 1, 0});
    const float nan = std::nanf("");
    rewards.write_rows(4, 1, &nan);
    f.close();
    fs::copy_file(data, dir / "big_reward.h5");
    auto h = dataset::h5::File::open(dir / "big_reward.h5", true);
    auto big = dataset::h5::Column::open(h, dataset::h5::ColumnSpec{"rewards", H5T_IEEE_F32LE, {}, 1, 0});
    const float one_and_a_half = 1.5f;
    big.write_rows(7, 1, &one_and_a_half);
    h.close();
    fs::copy_file(data, dir / "nan_obs.h5");
    auto g = dataset::h5::File::open(dir / "nan_obs.h5", true);
    const dataset::h5::Id f16 = dataset::h5::float16_type();
    auto obs = dataset::h5::Column::open(g, dataset::h5::ColumnSpec{"observations", f16.get(), {dim}, 1, 0});
    std::vector<std::uint16_t> row(dim);
    obs.read_rows(2, 1, f16.get(), row.data());
    row[9] = 0x7E00;  // a float16 quiet NaN
    obs.write_rows(2, 1, row.data());
    g.close();
  }
  const std::string common = "train --data " + data + " --steps 5 ";
  const Case cases[] = {
      {"TrainObservationDimMismatch",
       "train --data " + (dir / "w16.h5").string() + " --repr pca --encoder " + (dir / "good" / "encoder.ckpt").string() +
           " --steps 5 --out " + (dir / "x").string(),
       "encoder\\.ckpt: encoder expects observations of dimension 5136, .*w16\\.h5 has 1296"},
      {"TrainUnknownRepr", common + "--repr foo --out " + (dir / "x").string(), "--repr foo: expected raw, pca, ae or vae"},
      {"TrainLatentNotPositive", common + "--repr pca --latent 0 --out " + (dir / "x").string(),
       "--latent 0: expected a positive latent dimension"},
      {"TrainAlphaNaN", common + "--repr pca --latent 4 --alpha nan --out " + (dir / "x").string(),
       "--alpha \\(cql\\.alpha\\) nan: expected a finite number >= 0"},
      {"TrainLogIntervalZero", common + "--repr pca --latent 4 --log-interval 0 --out " + (dir / "x").string(),
       "--log-interval \\(log_interval_steps\\) 0: expected a positive number of steps"},
      {"TrainCheckpointTruncated", "train --resume " + (dir / "trunc").string(),
       "cql\\.ckpt: checkpoint is truncated or padded"},
      {"TrainDatasetWrongVersion", "train --data " + (dir / "v99.h5").string() + " --repr pca --steps 5 --out " + (dir / "x").string(),
       "v99\\.h5: dataset format version 99, this skyrelay reads 1"},
      {"TrainRunExists", train_args(dir / "good", "", 10), "good: holds a run already; pass --resume"},
      {"TrainRawBeyondFloat16",
       "train --data " + (dir / "wide.h5").string() + " --repr raw --encoder " + (dir / "raw.ckpt").string() +
           " --steps 5 --out " + (dir / "x").string(),
       "wide\\.h5: row " + std::to_string(bad_row) + ", feature " + std::to_string(bad_feature) +
           " standardises to .*, beyond float16's range; fit the raw encoder on every row"},
      {"TrainDatasetNaN", "train --data " + (dir / "nan_reward.h5").string() + " --repr pca --steps 5 --out " +
           (dir / "x").string(), "nan_reward\\.h5: rewards\\[4\\] = nan, expected a finite number"},
      {"TrainDatasetRewardBeyondOne", "train --data " + (dir / "big_reward.h5").string() + " --repr pca --steps 5 --out " +
           (dir / "x").string(), "big_reward\\.h5: rewards\\[7\\] = 1\\.5, expected 0\\.\\.1 \\(the users served over the bound N\\*\\)"},
      {"TrainDatasetNaNObservation", "train --data " + (dir / "nan_obs.h5").string() + " --repr pca --steps 5 --out " +
           (dir / "x").string(), "nan_obs\\.h5: observations row 2, feature 9 is NaN, expected a finite number"},
      {"TrainEncoderLatentMismatch",
       common + "--repr pca --latent 8 --encoder " + (dir / "good" / "encoder.ckpt").string() + " --out " +
           (dir / "x").string(),
       "encoder\\.ckpt: encoder has latent dimension 16, the run's --latent is 8; give --latent 16"},
      {"EvaluateStepsOutOfRange", "evaluate --baseline random --data " + data + " --steps -7 --out " + (dir / "x").string(),
       "--steps: expected 1\\.\\.1000000 \\(or -1 for the scenario's T\\), got -7"},
      {"TrainEncoderIsAFolder", common + "--repr pca --encoder " + dir.path().string() + " --out " + (dir / "x").string(),
       "is a directory, expected a checkpoint"},
      {"TrainHiddenUnitsTooWide", common + "--repr ae --hidden-units 1000000000 --out " + (dir / "x").string(),
       "hidden_units '1000000000': expected widths 1\\.\\.16384 separated by commas"},
      {"EvaluateOutputIsTheDataset", "evaluate --baseline random --data " + data + " --out " + data,
       "--out .*: the same file as the input --data"},
      {"EvaluateOutputIsTheObservationCache",
       "evaluate --baseline random --data " + data + " --out " + (small_dataset().parent_path() / "synth.obscache").string(),
       "--out .*synth\\.obscache: the same file as the input the observation cache"},
      {"EvaluateOutputIsTheTerrainStack",
       "evaluate --baseline random --data " + data + " --out " + (small_dataset().parent_path() / "synth.tif").string(),
       "--out .*synth\\.tif: the same file as the input terrain\\.stack"},
      {"EvaluateOutputIsTheRunsCheckpoint",
       "evaluate --run " + (dir / "good").string() + " --out " + (dir / "good" / "cql.ckpt").string(),
       "--out .*cql\\.ckpt: the same file as the input --run's cql\\.ckpt"},
      {"ExperimentReportScriptMissing", "experiment --out " + (dir / "x").string() + " --report-script " +
           (dir / "nope.py").string(), "nope\\.py: report script not found \\(--report-script\\)"},
      {"ExperimentScenarioMissing", "experiment --profile " + (dir / "no_scenario.toml").string() + " --out " +
           (dir / "x").string(), "scenario '.*none\\.toml' not found"},
      {"ExperimentSeedsNegative", "experiment --seeds -2 --out " + (dir / "x").string(),
       "--seeds -2: expected a number of seeds 1\\.\\.1000 \\(0: the profile's\\)"},
      {"ExperimentSeedsTooMany", "experiment --seeds 100000000 --out " + (dir / "x").string(),
       "--seeds 100000000: expected a number of seeds 1\\.\\.1000 \\(0: the profile's\\)"},
      {"TrainResumeEditedConfig", "train --resume " + (dir / "edited").string(),
       "edited/config\\.toml: cql\\.hidden_layers = 3, but the run was trained to step 10 with cql\\.hidden_layers = "
       "2; a resume continues the run's own config"},
      {"TrainResumeWithASetting", "train --resume " + (dir / "good").string() + " --log-interval 5",
       "--log-interval: --resume continues the run's own config \\(only --data and --steps may be given\\)"},
      {"TrainResumeFewerSteps", "train --resume " + (dir / "good").string() + " --steps 5",
       "--steps 5: the run in .*good has done 10 steps already"},
  };
  std::ofstream(dir / "no_scenario.toml") << "scenario = \"" << (dir / "none.toml").string() << "\"\n";
  const std::string data_bytes = read_file_bytes(data), ckpt_bytes = read_file_bytes(dir / "good" / "cql.ckpt");
  for (const Case& c : cases) {
    const CommandResult r = run_skyrelay("--no-progress " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    std::istringstream lines(r.output);
    std::string line, error;
    int n = 0;
    while (std::getline(lines, line))
      if (line.find("[error]") != std::string::npos) {
        ++n;
        error = line;
      }
    EXPECT_EQ(n, 1) << c.name << ": " << r.output;
    EXPECT_TRUE(std::regex_search(error, std::regex(c.pattern))) << c.name << ": " << error;
    EXPECT_FALSE(fs::exists(dir / "x")) << c.name << ": a run folder was created";
  }
  {  // A run that fails in a folder that was there already takes its own files back out of it.
    fs::create_directories(dir / "mine");
    std::ofstream(dir / "mine" / "notes.txt") << "the user's\n";
    const CommandResult r = run_skyrelay("--no-progress train --data " + (dir / "wide.h5").string() +
                                         " --repr raw --encoder " + (dir / "raw.ckpt").string() + " --steps 5 --out " +
                                         (dir / "mine").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir / "mine")) left.push_back(e.path().filename().string());
    EXPECT_EQ(left, std::vector<std::string>{"notes.txt"});
  }
  EXPECT_TRUE(read_file_bytes(data) == data_bytes) << "the dataset was changed";
  EXPECT_TRUE(read_file_bytes(dir / "good" / "cql.ckpt") == ckpt_bytes) << "the run's checkpoint was changed";
}

}  // namespace
}  // namespace skyrelay::test
