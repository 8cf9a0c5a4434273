// The whole accelerator model end to end, through the td3sim binary: the summary's numbers on
// a tiny config against closed forms computed here, bit-identical learning with the golden
// agent, and a VCD trace read back.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>
#include <vector>

#include "cli/cli_helpers.h"
#include "cli/run_results.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing_support::capture;
using testing_support::read;

fs::path fresh(const std::string& name) {
  return testing_support::fresh_path("systemc_" + name);
}

// A numeric CSV: its header line and its rows.
struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
};

Csv read_csv(const fs::path& p) {
  std::istringstream in(read(p));
  Csv csv;
  std::getline(in, csv.header);
  for (std::string line; std::getline(in, line);) {
    std::istringstream cells(line);
    std::vector<double> v;
    for (std::string cell; std::getline(cells, cell, ',');) v.push_back(std::stod(cell));
    csv.rows.push_back(v);
  }
  return csv;
}

// ---- the tiny system: a 4×4 array whose memories and converter never hold it up -------------

const char* kTinyHardware =
    " --set hw.array.rows=4 --set hw.array.cols=4"
    " --set hw.converter.elements_per_cycle=65536 --set hw.converter.latency=0"
    " --set hw.weight_buffer.ports=65536 --set hw.weight_buffer.latency=0"
    " --set hw.intermediate_buffer.ports=65536 --set hw.intermediate_buffer.latency=0"
    " --set hw.gradient_buffer.ports=65536 --set hw.gradient_buffer.latency=0";

// The cost of one (M×K)·(K×N) GEMM: the WS closed form on a 4×4 array, or its MACs.
double ws(int64_t m, int64_t k, int64_t n) {
  auto up = [](int64_t a, int64_t b) { return (a + b - 1) / b; };
  return static_cast<double>(up(k, 4) * up(n, 4) * (2 * 4 + 4 + m - 2));
}
double macs(int64_t m, int64_t k, int64_t n) {
  return static_cast<double>(m) * k * n;
}
using GemmCost = double (*)(int64_t, int64_t, int64_t);

// Σ over the layers of a forward pass with batch M.
double forward(int64_t m, const std::vector<int64_t>& sizes, GemmCost cost = ws) {
  double c = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) c += cost(m, sizes[l], sizes[l + 1]);
  return c;
}

// Weight gradients of every layer, and deltas through layers 1.. (and layer 0 if `input`).
double backward(int64_t b, const std::vector<int64_t>& sizes, bool grads, bool input,
                GemmCost cost = ws) {
  double c = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    if (grads) c += cost(sizes[l], b, sizes[l + 1]);
    if (l > 0 || input) c += cost(b, sizes[l + 1], sizes[l]);
  }
  return c;
}

int64_t params(const std::vector<int64_t>& sizes) {
  int64_t n = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) n += sizes[l] * sizes[l + 1] + sizes[l + 1];
  return n;
}

// The tiny system: Hopper, BFP12 with separate critics of [8, 8], batch 8, 10 training iterations
// after 20 random steps, a host step of 50 µs; `extra` adds or overrides keys.
const int64_t B = 8;
const std::vector<int64_t> kActor = {11, 8, 8, 3}, kCritic = {14, 8, 8, 1};

json tiny_estimate(const std::string& extra) {
  int code = 0;
  const std::string out = capture(
      "estimate --env hopper --hw literal --variant bfp12 --seed 1 -n 10 --fill 20 --json"
      " --set td3.hidden=[8,8] --set td3.batch_size=8 --set env.host_step_us=50" +
          extra,
      &code);
  EXPECT_EQ(code, 0) << out;
  return code == 0 ? json::parse(out) : json::object();
}

TEST(SystemC, TinySystemsSummaryMatchesTheClosedForms) {
  const json r = tiny_estimate(std::string(kTinyHardware) + " --cpu-iterations 30");
  ASSERT_TRUE(r.contains("fips"));
  const std::vector<int64_t>&actor = kActor, &critic = kCritic;
  // The paper's units at their defaults: loss unit 1 multiplier + 1 adder, WUU 2 + 1 and a
  // special unit, 12 cycles of latency each; LFSR 16 words per cycle; HBM 32 channels of 32 B.
  const double rmsprop = 3;  // max(ceil(4/2), 3/1, 2/1) cycles per parameter
  std::map<std::string, double> expected = {
      {"decision", 1 + forward(1, actor) + std::ceil(3 * 12 / 16.0)},
      {"store", 64 + std::ceil(108 / 32.0)},
      {"sample", std::ceil((B * 2 + B * 3 * 12) / 16.0) + 64 + std::ceil(108 / 32.0)},
      {"target_actor_fw", forward(B, actor)},
      {"target_critic_fw", 2 * forward(B, critic)},
      {"critic_fw", 2 * forward(B, critic)},
      {"critic_loss", 12 + B * 6},
      {"critic_bp", 2 * backward(B, critic, true, false)},
      {"critic_wu", 12 + rmsprop * 2 * params(critic)},
      // Every second iteration (policy delay 2), so half on average over 10.
      {"actor_fw", (forward(B, actor) + forward(B, critic)) / 2},
      {"actor_loss", (12 + B * 1) / 2.0},
      {"actor_bp", (backward(B, critic, false, true) + backward(B, actor, true, false)) / 2},
      {"actor_wu", (12 + rmsprop * params(actor)) / 2},
      {"target_sync", (12 + 2 * params(critic) + params(actor)) / 2.0},
  };
  const json& stages = r["cycles_per_iteration"]["by_stage"];
  ASSERT_EQ(stages.size(), expected.size());
  double accelerator = 0;
  for (const auto& [stage, cycles] : expected) {
    EXPECT_DOUBLE_EQ(stages[stage].get<double>(), cycles) << stage;
    accelerator += cycles;
  }
  // Host: 50 µs per step; PCIe Gen3 ×16 at 85%: 1 µs plus bytes / bandwidth per transfer, for
  // s (44 B), a (12 B), the transition (108 B) and the training command (4 B).
  const double bandwidth = 8e9 * 128 / 130 / 8 * 16 * 0.85;
  double pcie_ps = 0;
  for (double bytes : {44.0, 12.0, 108.0, 4.0})
    pcie_ps += std::llround(1e6 + bytes / bandwidth * 1e12);
  const json& phases = r["cycles_per_iteration"]["by_phase"];
  EXPECT_DOUBLE_EQ(phases["host"].get<double>(), 8000.0);
  EXPECT_NEAR(phases["pcie"].get<double>(), pcie_ps * 160 / 1e6, 1e-9);
  EXPECT_DOUBLE_EQ(phases["forward"].get<double>(),
                   expected["target_actor_fw"] + expected["target_critic_fw"] +
                       expected["critic_fw"] + expected["actor_fw"]);
  const double total = accelerator + 8000.0 + pcie_ps * 160 / 1e6;
  EXPECT_NEAR(r["cycles_per_iteration"]["total"].get<double>(), total, 1e-6);
  EXPECT_NEAR(r["seconds_per_iteration"].get<double>(), total / 160e6, 1e-15);
  EXPECT_NEAR(r["fips"].get<double>(), 160e6 / total, 1e-6);
  EXPECT_EQ(r["training_iterations"], 10);
  // This machine's own speed when asked (per CPU second, the conditions beside it), and the
  // modelled speed-up.
  const json& cpu = r["this_cpu"];
  ASSERT_GT(cpu["fips"].get<double>(), 0.0);
  EXPECT_EQ(cpu["iterations"], 30);
  EXPECT_NEAR(cpu["fips"].get<double>(), 30 / cpu["cpu_seconds"].get<double>(), 1e-9);
  EXPECT_NEAR(cpu["wall_fips"].get<double>(), 30 / cpu["wall_seconds"].get<double>(), 1e-9);
  EXPECT_GE(cpu["wall_seconds"].get<double>(), 0.9 * cpu["cpu_seconds"].get<double>());
  EXPECT_EQ(cpu["threads"], 1);
  EXPECT_GE(cpu["load_average"].get<double>(), 0.0);
  EXPECT_FALSE(cpu["cpu"].get<std::string>().empty());
  EXPECT_EQ(cpu["measured_at"].get<std::string>().size(), 20u);  // 2026-12-25T12:00:00Z
  EXPECT_NEAR(r["speedup_over_this_cpu"].get<double>(),
              r["fips"].get<double>() / cpu["fips"].get<double>(), 1e-9);
  EXPECT_FALSE(tiny_estimate(kTinyHardware).contains("this_cpu")) << "opt-in";
  // Nothing the kernel's clock saw is left out of the phases.
  EXPECT_EQ(r["all_iterations"]["count"], 30);
  EXPECT_NEAR(r["kernel_seconds"].get<double>(), r["all_iterations"]["seconds"].get<double>(),
              1e-12);
  // The array's MACs are the GEMMs' own: per training iteration the same closed shapes, and the
  // peak is the FIPS of 16 PEs doing one of them on every cycle.
  const double iteration_macs =
      forward(1, actor, macs) + forward(B, actor, macs) + 4 * forward(B, critic, macs) +
      2 * backward(B, critic, true, false, macs) +
      (forward(B, actor, macs) + forward(B, critic, macs) + backward(B, critic, false, true, macs) +
       backward(B, actor, true, false, macs)) /
          2;
  const json& array = r["array"];
  EXPECT_DOUBLE_EQ(array["macs_per_iteration"].get<double>(), iteration_macs);
  EXPECT_NEAR(array["peak_fips"].get<double>(), 16 * 160e6 / iteration_macs, 1e-6);
  EXPECT_NEAR(array["share_of_peak"].get<double>(),
              r["fips"].get<double>() / array["peak_fips"].get<double>(), 1e-12);
  EXPECT_GT(array["utilisation_while_busy"].get<double>(), 0.0);
  EXPECT_LE(array["utilisation_while_busy"].get<double>(), 1.0);
}

// The same tiny system with double-buffered weights and pipelined folds: the forward stages
// follow the pipelined closed form (folds max(M, 2R + C - 2) = 10 cycles apart at M = 8), and the
// decision's batch of 1, below R, runs double-buffered.
TEST(SystemC, TinySystemWithPipelinedFoldsFollowsItsClosedForm) {
  const json r = tiny_estimate(std::string(kTinyHardware) +
                               " --set hw.array.double_buffer=true"
                               " --set hw.array.pipelined_folds=true");
  ASSERT_TRUE(r.contains("fips"));
  const GemmCost buffered = [](int64_t m, int64_t k, int64_t n) {
    return static_cast<double>(4 + (k + 3) / 4 * ((n + 3) / 4) * (m + 6));
  };
  const GemmCost pipelined = [](int64_t m, int64_t k, int64_t n) {
    const int64_t folds = (k + 3) / 4 * ((n + 3) / 4);
    if (m < 4) return static_cast<double>(4 + folds * (m + 6));
    return static_cast<double>(4 + (folds - 1) * std::max<int64_t>(m, 10) + m + 6);
  };
  const json& stages = r["cycles_per_iteration"]["by_stage"];
  EXPECT_DOUBLE_EQ(stages["target_actor_fw"].get<double>(), forward(B, kActor, pipelined));
  EXPECT_DOUBLE_EQ(stages["critic_fw"].get<double>(), 2 * forward(B, kCritic, pipelined));
  EXPECT_DOUBLE_EQ(stages["decision"].get<double>(),
                   1 + forward(1, kActor, buffered) + std::ceil(3 * 12 / 16.0));
  EXPECT_LT(forward(B, kCritic, pipelined), forward(B, kCritic, buffered));
  // Each of the 16 PEs carries one more flip-flop: the tag of a new fold's first row.
  const json plain =
      tiny_estimate(std::string(kTinyHardware) + " --set hw.array.double_buffer=true");
  ASSERT_TRUE(plain.contains("resources"));
  EXPECT_DOUBLE_EQ(r["resources"]["units"]["systolic_array"]["ff"].get<double>() -
                       plain["resources"]["units"]["systolic_array"]["ff"].get<double>(),
                   16.0);
}

TEST(SystemC, TwoArraysSplitByHeadsRunTheCriticsSideBySide) {
  const json stages =
      tiny_estimate(std::string(" --set hw.array.count=2 --set hw.array.split=heads") +
                    kTinyHardware)["cycles_per_iteration"]["by_stage"];
  const std::vector<int64_t>&actor = kActor, &critic = kCritic;
  // The actors split the batch over both arrays (4 rows each); each critic has an array to
  // itself, so the two run in the time of one.
  EXPECT_DOUBLE_EQ(stages["target_actor_fw"].get<double>(), forward(4, actor));
  EXPECT_DOUBLE_EQ(stages["target_critic_fw"].get<double>(), forward(8, critic));
  EXPECT_DOUBLE_EQ(stages["critic_fw"].get<double>(), forward(8, critic));
  EXPECT_DOUBLE_EQ(stages["critic_bp"].get<double>(), backward(8, critic, true, false));
  EXPECT_DOUBLE_EQ(stages["actor_fw"].get<double>(), (forward(4, actor) + forward(8, critic)) / 2);
}

TEST(SystemC, PowerIsStaticPlusEnergyPerActionOverTimeAndResourcesSayWhatDoesNotFit) {
  std::string energies;
  for (const char* k : {"fp32_mac_pj", "bfp_mac_pj_per_bit2", "fp32_multiply_pj", "fp32_add_pj",
                        "fp32_special_pj", "conversion_pj", "bram_read_pj_per_byte",
                        "bram_write_pj_per_byte", "hbm_pj_per_byte", "lfsr_word_pj"}) {
    energies += std::string(" --set hw.energy.") + k + "=0";
  }
  const json r = tiny_estimate(
      " --set hw.energy.static_w=7 --set hw.energy.bfp_mac_pj_base=1"
      " --set hw.energy.pcie_pj_per_byte=2 --set hw.device.capacity.dsp=10"
      " --set hw.array.rows=4 --set hw.array.cols=4 --set hw.weight_buffer.capacity_kib=64"
      " --set hw.intermediate_buffer.capacity_kib=64 --set hw.gradient_buffer.capacity_kib=64" +
      energies);
  ASSERT_TRUE(r.contains("power"));
  const std::vector<int64_t>&actor = kActor, &critic = kCritic;
  // 10 training iterations (5 with the actor's update); the 20 fill steps act at random.
  const double critic_macs = forward(1, actor, macs) + forward(B, actor, macs) +
                             4 * forward(B, critic, macs) +
                             2 * backward(B, critic, true, false, macs);
  const double actor_macs = forward(B, actor, macs) + forward(B, critic, macs) +
                            backward(B, critic, false, true, macs) +
                            backward(B, actor, true, false, macs);
  const double total_macs = 10 * critic_macs + 5 * actor_macs;
  EXPECT_EQ(r["array"]["macs"].get<double>(), total_macs);
  // Power is over the training iterations, the window of FIPS: their 10 decision stages make
  // every MAC, and PCIe carries 44 + 12 + 108 bytes in each step, 4 more per training iteration.
  const double pcie_bytes = 10 * (44 + 12 + 108) + 10 * 4;
  const double seconds = 10 * r["seconds_per_iteration"].get<double>();
  const json& p = r["power"];
  EXPECT_DOUBLE_EQ(p["static_w"].get<double>(), 7.0);
  EXPECT_NEAR(p["units_w"]["systolic_array"].get<double>(), total_macs * 1e-12 / seconds, 1e-15);
  EXPECT_NEAR(p["units_w"]["pcie_bridge"].get<double>(), 2 * pcie_bytes * 1e-12 / seconds, 1e-15);
  EXPECT_NEAR(p["total_w"].get<double>(), 7.0 + (total_macs + 2 * pcie_bytes) * 1e-12 / seconds,
              1e-12);
  EXPECT_NEAR(p["fips_per_w"].get<double>(), r["fips"].get<double>() / p["total_w"].get<double>(),
              1e-9);
  // The random start steps before them do not dilute it: a longer fill, the same power.
  int code = 0;
  const std::string longer = capture(
      "estimate --env hopper --hw literal --variant bfp12 --seed 1 -n 10 --fill 60 --json"
      " --set td3.hidden=[8,8] --set td3.batch_size=8 --set env.host_step_us=50"
      " --set hw.energy.static_w=7 --set hw.energy.bfp_mac_pj_base=1"
      " --set hw.energy.pcie_pj_per_byte=2 --set hw.array.rows=4 --set hw.array.cols=4"
      " --set hw.weight_buffer.capacity_kib=64 --set hw.intermediate_buffer.capacity_kib=64"
      " --set hw.gradient_buffer.capacity_kib=64" +
          energies,
      &code);
  ASSERT_EQ(code, 0) << longer;
  EXPECT_NEAR(json::parse(longer)["power"]["total_w"].get<double>(), p["total_w"].get<double>(),
              1e-12);
  // 16 BFP12 PEs take one DSP48E2 each (their accumulators none); the fp32 units 3 per
  // multiplier and 2 per adder: the loss unit 5, the WUU 8; the shell 4. Against a 10-DSP device
  // that does not fit.
  const json& res = r["resources"];
  EXPECT_EQ(res["units"]["systolic_array"]["dsp"].get<double>(), 16.0);
  EXPECT_EQ(res["total"]["dsp"].get<double>(), 16.0 + 5 + 8 + 4);
  EXPECT_FALSE(res["fits"].get<bool>());
  EXPECT_EQ(res["over_capacity"], json::array({"dsp"}));
}

// Every energy term, each set to its own value: every unit's power is its own actions in the
// power's window (reported beside it) times the energies docs/costs.md gives it, over that
// window's time, and every action the power charges was counted. BFP12 exercises every term but
// the fp32 MAC, which TD3-ori's GEMMs exercise.
TEST(SystemC, EveryEnergyTermChargesTheActionsOfItsUnit) {
  const std::map<std::string, double> pj = {
      {"fp32_mac_pj", 3},       {"bfp_mac_pj_per_bit2", 0.5},  {"bfp_mac_pj_base", 7},
      {"fp32_multiply_pj", 11}, {"fp32_add_pj", 13},           {"fp32_special_pj", 17},
      {"conversion_pj", 19},    {"bram_read_pj_per_byte", 23}, {"bram_write_pj_per_byte", 29},
      {"hbm_pj_per_byte", 31},  {"pcie_pj_per_byte", 37},      {"lfsr_word_pj", 41}};
  std::string set = " --set hw.energy.static_w=5";
  for (const auto& [k, v] : pj) set += " --set hw.energy." + k + "=" + std::to_string(v);
  for (const char* variant : {"bfp12", "td3_ori"}) {
    int code = 0;
    const std::string out = capture(std::string("estimate --env hopper --variant ") + variant +
                                        " --seed 1 -n 10 --fill 20 --json --cpu-iterations 0"
                                        " --set td3.hidden=[8,8] --set td3.batch_size=8" +
                                        set,
                                    &code);
    ASSERT_EQ(code, 0) << out;
    const json p = json::parse(out)["power"];
    const json& a = p["actions"];
    const double bits = 13;                               // BFP12's signed 13-bit mantissas
    auto n = [&](const char* unit, const char* action) {  // 0: never counted in the window
      return a.contains(unit) && a[unit].contains(action) ? a[unit][action].get<double>() : 0.0;
    };
    std::map<std::string, double> expected = {
        {"systolic_array",
         n("systolic_array", "macs_bfp") * (7 + 0.5 * bits * bits) +
             (a["systolic_array"].contains("macs_fp32") ? n("systolic_array", "macs_fp32") * 3
                                                        : 0.0)},
        {"fp_bfp_converter", n("fp_bfp_converter", "conversions") * 19},
        {"hbm_replay_buffer",
         (n("hbm_replay_buffer", "bytes_read") + n("hbm_replay_buffer", "bytes_written")) * 31},
        {"lfsr_noise", (n("lfsr_noise", "uniforms") + 2 * n("lfsr_noise", "indices") +
                        12 * n("lfsr_noise", "normals")) *
                           41},
        {"pcie_bridge", n("pcie_bridge", "bytes") * 37},
        {"controller", 0.0}};  // accounted, with no energy of its own (in the static power)
    for (const char* buffer : {"weight_buffer", "intermediate_buffer", "gradient_buffer"}) {
      expected[buffer] = n(buffer, "bytes_read") * 23 + n(buffer, "bytes_written") * 29;
    }
    for (const char* unit : {"loss_unit", "wuu"}) {
      expected[unit] = n(unit, "fp32_multiplies") * 11 + n(unit, "fp32_adds") * 13 +
                       n(unit, "fp32_specials") * 17;
    }
    const double seconds = p["seconds"];
    ASSERT_GT(seconds, 0);
    double dynamic = 0;
    for (const auto& [unit, e] : expected) {
      EXPECT_NEAR(p["units_w"][unit].get<double>(), e * 1e-12 / seconds, 1e-12 * e / seconds)
          << variant << " " << unit;
      dynamic += e * 1e-12 / seconds;
    }
    EXPECT_EQ(p["units_w"].size(), expected.size());
    EXPECT_NEAR(p["total_w"].get<double>(), 5 + dynamic, 1e-9);
    // Each term was exercised: its actions were counted in the window.
    const bool bfp = std::string(variant) == "bfp12";
    for (const auto& [unit, action] : std::vector<std::pair<const char*, const char*>>{
             {"systolic_array", bfp ? "macs_bfp" : "macs_fp32"},
             {"loss_unit", "fp32_multiplies"},
             {"loss_unit", "fp32_adds"},
             {"wuu", "fp32_specials"},
             {"weight_buffer", "bytes_read"},
             {"weight_buffer", "bytes_written"},
             {"hbm_replay_buffer", "bytes_read"},
             {"hbm_replay_buffer", "bytes_written"},
             {"pcie_bridge", "bytes"},
             {"lfsr_noise", "normals"},
             {"lfsr_noise", "indices"}}) {
      EXPECT_GT(n(unit, action), 0) << variant << " " << unit << "." << action;
    }
    if (bfp) {
      EXPECT_GT(n("fp_bfp_converter", "conversions"), 0);
    }
  }
}

// ---- bit identity with the golden agent -------------------------------------------------------

std::string tiny_run(const fs::path& out, const std::string& model) {
  return "run --env hopper --hw literal --variant bfp12_ts1 --seed 5 --model " + model + " --out " +
         out.string() +
         " --steps 2400 --set td3.hidden=[16,16] --set td3.critic.shared_width=20"
         " --set td3.critic.subset=12 --set td3.batch_size=16 --set td3.start_steps=300"
         " --set td3.replay_capacity=3000 --set run.eval_every=800 --set run.eval_episodes=1"
         " --set run.checkpoint_every=0 --set run.progress_seconds=0";
}

TEST(SystemC, LearnsExactlyWhatTheGoldenAgentLearns) {
  const fs::path golden = fresh("golden"), model = fresh("model");
  int code = 0;
  capture(tiny_run(golden, "functional"), &code);
  ASSERT_EQ(code, 0);
  capture(tiny_run(model, "systemc"), &code);
  ASSERT_EQ(code, 0);
  // 2100 training iterations after 300 random start steps, 1050 policy-delay cycles.
  const json summary = json::parse(read(model / "summary.json"));
  EXPECT_EQ(summary["train_iterations"], 2100);
  EXPECT_EQ(summary["accelerator"]["training_iterations"], 2100);
  testing_support::expect_same_results(golden, model, /*same_model=*/false);
  EXPECT_TRUE(
      json::parse(read(model / "checkpoint" / "manifest.json"))["state"].contains("accelerator"));
  // One cycles.csv row per training iteration; each row's phases add up to its total.
  const Csv cycles = read_csv(model / "cycles.csv");
  EXPECT_EQ(cycles.header,
            "step,total,host,pcie,decision,sample,forward,backward,loss,weight_update,"
            "target_sync");
  for (const std::vector<double>& v : cycles.rows) {
    ASSERT_EQ(v.size(), 11u);
    double sum = 0;
    for (size_t i = 2; i < v.size(); ++i) sum += v[i];
    EXPECT_NEAR(v[1], sum, 1e-6 * v[1]);
  }
  EXPECT_EQ(cycles.rows.size(), 2100u);
}

// The overlapped flow serves a decision inside a training iteration, but the agent computes each
// command whole when the controller takes it, so even stochastic rounding, whose one stream every
// GEMM draws from, sees the golden agent's order.
TEST(SystemC, OverlappedFlowLearnsExactlyWhatTheGoldenAgentLearnsWithStochasticRounding) {
  const fs::path golden = fresh("golden_stochastic"), model = fresh("overlapped_stochastic");
  const std::string stochastic =
      " --set td3.numerics.forward.rounding=stochastic --set "
      "td3.numerics.gradient.rounding=stochastic";
  int code = 0;
  capture(tiny_run(golden, "functional") + stochastic, &code);
  ASSERT_EQ(code, 0);
  capture(tiny_run(model, "systemc") + stochastic + " --set hw.flow=overlapped", &code);
  ASSERT_EQ(code, 0);
  testing_support::expect_same_results(golden, model, /*same_model=*/false);
}

// ---- the controller's flows -------------------------------------------------------------------

// A tiny run in the overlapped flow, its cycles.csv read back. policy_delay 10^6: no iteration
// steps the actor, so every decision may be served at the training iteration's first stage
// boundary after it arrived.
Csv overlapped_cycles(const std::string& name, const std::string& extra) {
  const fs::path dir = fresh(name);
  int code = 0;
  const std::string out = capture(
      "run --env hopper --hw literal --variant bfp12 --seed 1 --model systemc --out " +
          dir.string() +
          " --steps 80 --set td3.start_steps=20 --set td3.replay_capacity=1000"
          " --set td3.policy_delay=1000000 --set hw.flow=overlapped --set run.eval_every=100000"
          " --set run.eval_episodes=1 --set run.checkpoint_every=0 --set run.progress_seconds=0" +
          extra,
      &code);
  EXPECT_EQ(code, 0) << out;
  return read_csv(dir / "cycles.csv");
}

// PCIe transfers of the tiny system in cycles (Gen3 ×16 at 85%, 1 µs each).
double pcie_cycles(double bytes) {
  const double bandwidth = 8e9 * 128 / 130 / 8 * 16 * 0.85;
  return static_cast<double>(std::llround(1e6 + bytes / bandwidth * 1e12)) * 160 / 1e6;
}

// Host-bound (a 50 µs MuJoCo step, 8000 cycles, against ~2000 of training): the training of
// step t runs beside the host's step t+1, so an iteration takes the host's chain only. The
// decision of t+1 arrives P(s) after the doorbell of t and waits for the next stage boundary:
// the end of target_actor_fw (the store of t was done while the doorbell crossed).
TEST(SystemC, OverlappedFlowHidesTrainingBehindAHostBoundLoop) {
  const Csv cycles = overlapped_cycles("overlap_host",
                                       " --set td3.hidden=[8,8] --set td3.batch_size=8"
                                       " --set env.host_step_us=50" +
                                           std::string(kTinyHardware));
  ASSERT_EQ(cycles.rows.size(), 60u);
  const double sample = std::ceil((B * 2 + B * 3 * 12) / 16.0) + 64 + std::ceil(108 / 32.0);
  const double boundary = sample + forward(B, kActor);
  ASSERT_GT(boundary, pcie_cycles(44));  // the decision arrives within target_actor_fw
  const double decision = 1 + forward(1, kActor) + std::ceil(3 * 12 / 16.0);
  const double period =
      boundary + decision + pcie_cycles(12) + 8000 + pcie_cycles(108) + pcie_cycles(4);
  for (size_t i = 3; i < cycles.rows.size(); ++i) {
    EXPECT_NEAR(cycles.rows[i][1], period, 1e-6) << "row " << i;
  }
  // The same iterations sequentially take the host chain plus all the accelerator's work.
  double accelerator = 0;
  for (size_t c = 4; c < cycles.rows.back().size(); ++c) accelerator += cycles.rows.back()[c];
  EXPECT_GT(accelerator, 1000.0);
  EXPECT_LT(cycles.rows.back()[1], cycles.rows.back()[2] + cycles.rows.back()[3] + accelerator);
}

// Accelerator-bound (no host step; training longer than the host's PCIe chain): the controller
// never waits, so an iteration takes exactly its accelerator cycles.
TEST(SystemC, OverlappedFlowKeepsTheAcceleratorBusyWhenTrainingIsLonger) {
  const Csv cycles = overlapped_cycles("overlap_accel",
                                       " --set td3.hidden=[64,64] --set td3.batch_size=64"
                                       " --set env.host_step_us=0");
  ASSERT_EQ(cycles.rows.size(), 60u);
  for (size_t i = 3; i < cycles.rows.size(); ++i) {
    const std::vector<double>& v = cycles.rows[i];
    double accelerator = 0;
    for (size_t c = 4; c < v.size(); ++c) accelerator += v[c];
    EXPECT_GT(accelerator, 4 * v[3]) << "row " << i;  // training outlasts the PCIe chain
    EXPECT_NEAR(v[1], accelerator, 1e-6) << "row " << i;
  }
}

// The tiny run on the model twice, the second with `change` (--set ...): both must learn the same
// numbers; returns their summaries' accelerator objects.
std::pair<json, json> tiny_runs_learning_alike(const std::string& name, const std::string& change) {
  const fs::path a = fresh(name + "_as_shipped"), b = fresh(name + "_changed");
  int code = 0;
  capture(tiny_run(a, "systemc"), &code);
  EXPECT_EQ(code, 0);
  capture(tiny_run(b, "systemc") + " " + change, &code);
  EXPECT_EQ(code, 0);
  testing_support::expect_same_results(a, b, /*same_model=*/false);
  return {json::parse(read(a / "summary.json"))["accelerator"],
          json::parse(read(b / "summary.json"))["accelerator"]};
}

TEST(SystemC, OverlappedFlowLearnsExactlyWhatTheSequentialFlowLearns) {
  const auto [a, b] = tiny_runs_learning_alike("flow", "--set hw.flow=overlapped");
  EXPECT_EQ(b["flow"], "overlapped");
  // The same work in less time: every stage's cycles agree (each command's cycles count for the
  // iteration that issued it), the iteration is shorter.
  for (const auto& [stage, cycles] : a["cycles_per_iteration"]["by_stage"].items()) {
    EXPECT_EQ(b["cycles_per_iteration"]["by_stage"][stage], cycles) << stage;
  }
  EXPECT_GT(b["fips"].get<double>(), a["fips"].get<double>());
  EXPECT_LT(b["seconds_per_iteration"].get<double>(),
            b["busy_seconds_per_iteration"].get<double>());
}

// cycles.csv has one iteration per row in both flows: each row holds the cycles of its own
// commands (its decision, store and training iteration), wherever the overlapped flow ran them,
// so every stage column equals the sequential flow's row for row; the actor steps on every
// second row (policy_delay 2), and the rows add up to the summary's training totals.
TEST(SystemC, CyclesCsvHasOneIterationPerRowInBothFlows) {
  const fs::path a = fresh("rows_sequential"), b = fresh("rows_overlapped");
  int code = 0;
  capture(tiny_run(a, "systemc"), &code);
  ASSERT_EQ(code, 0);
  capture(tiny_run(b, "systemc") + " --set hw.flow=overlapped", &code);
  ASSERT_EQ(code, 0);
  const Csv sequential = read_csv(a / "cycles.csv"), overlapped = read_csv(b / "cycles.csv");
  ASSERT_EQ(sequential.rows.size(), 2100u);
  ASSERT_EQ(overlapped.rows.size(), 2100u);
  const json summary = json::parse(read(b / "summary.json"))["accelerator"];
  std::vector<double> sums(11, 0.0);
  for (size_t i = 0; i < overlapped.rows.size(); ++i) {
    const std::vector<double>& s = sequential.rows[i];
    const std::vector<double>& o = overlapped.rows[i];
    ASSERT_EQ(o.size(), 11u);
    EXPECT_EQ(o[0], 300.0 + static_cast<double>(i)) << "row " << i;  // the step
    EXPECT_EQ(o[0], s[0]);
    for (size_t c = 4; c < o.size(); ++c) EXPECT_EQ(o[c], s[c]) << "row " << i << " column " << c;
    // target_sync runs in the iterations that step the actor: the 2nd, 4th, ... of training.
    EXPECT_EQ(o[10] > 0, i % 2 == 1) << "row " << i;
    for (size_t c = 2; c < o.size(); ++c) sums[c] += o[c];
  }
  // Every training iteration's commands are in the rows; the summary adds the fences' link time.
  const char* phases[] = {"decision", "sample",        "forward",    "backward",
                          "loss",     "weight_update", "target_sync"};
  for (size_t c = 4; c < 11; ++c) {
    const double per_iteration =
        summary["cycles_per_iteration"]["by_phase"][phases[c - 4]].get<double>();
    EXPECT_NEAR(sums[c] / 2100, per_iteration, 1e-9 * per_iteration) << phases[c - 4];
  }
  EXPECT_NEAR(sums[2] / 2100, summary["cycles_per_iteration"]["by_phase"]["host"].get<double>(),
              1e-6);
}

// ---- gem5's view: stats.txt / stats.json, gemms.csv, hierarchy.json --------------------------

// The value at a dotted path of `j` (names hold no dots).
const json* at_path(const json& j, const std::string& path) {
  const json* node = &j;
  std::stringstream in(path);
  for (std::string key; std::getline(in, key, '.');) {
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
  }
  return node;
}

// Every number of the run's accelerator report is in stats.json and stats.txt with its value and
// a description. The GEMM table's rows, recomputed by hand, give the array's MACs, each GEMM's
// cycles (its slowest unit) and bounding unit, and every unit's wait counters.
TEST(SystemC, StatsFilesHoldEveryCounterOfTheSummaryWithADescriptionAndTheGemmTable) {
  const fs::path dir = fresh("stats");
  int code = 0;
  capture(tiny_run(dir, "systemc") + " --set hw.flow=overlapped", &code);
  ASSERT_EQ(code, 0);
  const json accelerator = json::parse(read(dir / "summary.json"))["accelerator"];
  const json stats = json::parse(read(dir / "stats.json"));
  ASSERT_GT(stats.size(), 150u);
  for (const auto& [name, entry] : stats.items()) {
    const json* value = at_path(accelerator, name);
    ASSERT_NE(value, nullptr) << name;
    if (value->is_boolean()) {
      EXPECT_EQ(entry["value"], value->get<bool>() ? 1 : 0) << name;
    } else {
      EXPECT_EQ(entry["value"], *value) << name;
    }
    EXPECT_GT(entry["description"].get<std::string>().size(), 10u) << name;
  }
  for (const char* name : {"fips", "power.total_w", "units.systolic_array.actions.macs_bfp",
                           "cycles_per_iteration.by_phase.backward"}) {
    EXPECT_TRUE(stats.contains(name)) << name;
  }
  ASSERT_FALSE(accelerator["waits"].empty());
  for (const auto& [unit, w] : accelerator["waits"].items()) {
    EXPECT_TRUE(stats.contains("waits." + unit + ".cycles_per_iteration")) << unit;
  }
  // stats.txt: `name value # description`, the same names and values.
  std::istringstream text(read(dir / "stats.txt"));
  size_t lines = 0;
  for (std::string line; std::getline(text, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cells(line);
    std::string name, value, hash;
    cells >> name >> value >> hash;
    ASSERT_EQ(hash, "#") << line;
    ASSERT_TRUE(stats.contains(name)) << name;
    EXPECT_NEAR(std::stod(value), stats[name]["value"].get<double>(),
                1e-9 * std::abs(stats[name]["value"].get<double>()))
        << name;
    ++lines;
  }
  EXPECT_EQ(lines, stats.size());

  // The GEMM table: each row's cycles are its slowest unit's, its bound that unit; the MACs add
  // up to the array's; a unit's waits are the rows' cycles beyond its own.
  const json& gemms = accelerator["gemms"];
  ASSERT_GT(gemms.size(), 20u);
  double macs = 0;
  std::map<std::string, double> waits;
  for (const json& g : gemms) {
    const double per = g["per_iteration"];
    macs += per * g["m"].get<double>() * g["k"].get<double>() * g["n"].get<double>();
    double slowest = 0;
    std::string bound;
    for (const auto& [unit, cycles] : g["unit_cycles_per_iteration"].items()) {
      if (cycles.get<double>() > slowest) slowest = cycles, bound = unit;
    }
    EXPECT_NEAR(slowest, g["cycles_per_iteration"].get<double>(), 1e-9 * slowest) << g.dump();
    EXPECT_EQ(g["bound"], bound) << g.dump();
    EXPECT_NEAR(g["cycles_each"].get<double>() * per, g["cycles_per_iteration"].get<double>(),
                1e-9 * slowest);
    for (const auto& [unit, cycles] : g["unit_cycles_per_iteration"].items()) {
      waits[unit] += g["cycles_per_iteration"].get<double>() - cycles.get<double>();
    }
  }
  EXPECT_NEAR(macs, accelerator["array"]["macs_per_iteration"].get<double>(), 1e-6 * macs);
  for (const auto& [unit, cycles] : waits) {
    const double reported = accelerator["waits"].contains(unit)
                                ? accelerator["waits"][unit]["cycles_per_iteration"].get<double>()
                                : 0.0;
    EXPECT_NEAR(reported, cycles, 1e-6 * (1 + cycles)) << unit;
  }
  // gemms.csv: a header and one line per row.
  std::istringstream csv(read(dir / "gemms.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("stage,net,kind,head,m,k,n,format_a,format_b,per_iteration", 0), 0u);
  size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, gemms.size());
}

// hierarchy.json: the elaborated tree, every unit a module with its config section, and the
// bindings between sockets the tree has.
TEST(SystemC, HierarchyJsonIsTheElaboratedTreeWithParametersAndBindings) {
  const fs::path dir = fresh("hierarchy");
  int code = 0;
  capture(tiny_run(dir, "systemc") + std::string(kTinyHardware), &code);
  ASSERT_EQ(code, 0);
  const json h = json::parse(read(dir / "hierarchy.json"));
  EXPECT_NE(h["kernel"].get<std::string>().find("SystemC"), std::string::npos);
  std::map<std::string, json> nodes;  // by path
  std::vector<const json*> todo = {&h["top"]};
  while (!todo.empty()) {
    const json* n = todo.back();
    todo.pop_back();
    nodes[n->at("path").get<std::string>()] = *n;
    if (n->contains("children")) {
      for (const json& c : n->at("children")) todo.push_back(&c);
    }
  }
  const json units = json::parse(read(dir / "summary.json"))["accelerator"]["units"];
  for (const auto& [unit, _] : units.items()) {
    const std::string path = "td3lite." + unit;
    ASSERT_TRUE(nodes.count(path)) << path;
    EXPECT_EQ(nodes[path]["kind"], "sc_module") << path;
    EXPECT_TRUE(nodes[path].contains("parameters")) << path;
  }
  EXPECT_EQ(nodes["td3lite.systolic_array"]["parameters"]["rows"], 4);
  EXPECT_EQ(nodes["td3lite.systolic_array"]["parameters"]["cols"], 4);
  EXPECT_EQ(nodes["td3lite.weight_buffer"]["parameters"]["ports"], 65536);
  EXPECT_EQ(nodes["td3lite.controller"]["parameters"]["flow"], "sequential");
  ASSERT_EQ(h["bindings"].size(), 10u);  // the nine units and the host link
  for (const json& b : h["bindings"]) {
    EXPECT_TRUE(nodes.count(b["initiator"])) << b.dump();
    EXPECT_TRUE(nodes.count(b["target"])) << b.dump();
    EXPECT_NE(nodes[b["target"]]["kind"].get<std::string>().find("socket"), std::string::npos);
  }
}

// hw.weight_update=layerwise: the WUU steps each layer once BP is done with it, beside the rest
// of BP. The agent computes the same numbers (TS subsets included), the WUU does the same fp32
// operations (the power model's inputs), and only the two optimizer stages get shorter.
TEST(SystemC, LayerwiseWeightUpdateLearnsTheSameAndShortensOnlyTheUpdateStages) {
  const auto [a, b] = tiny_runs_learning_alike("weight_update", "--set hw.weight_update=layerwise");
  EXPECT_EQ(a["units"]["wuu"]["actions"], b["units"]["wuu"]["actions"]);
  for (const auto& [stage, cycles] : a["cycles_per_iteration"]["by_stage"].items()) {
    const double c = cycles.get<double>(), l = b["cycles_per_iteration"]["by_stage"][stage];
    if (stage == "critic_wu" || stage == "actor_wu") {
      EXPECT_LT(l, c) << stage;
    } else {
      EXPECT_EQ(l, c) << stage;
    }
  }
  EXPECT_GT(b["fips"].get<double>(), a["fips"].get<double>());
}

// ---- the VCD trace ------------------------------------------------------------------------------

TEST(SystemC, TheTraceGoesIntoTheRunDirectoryByDefault) {
  const fs::path dir = fresh("trace_default");
  int code = 0;
  capture("run --env hopper --steps 105 --out " + dir.string() +
              " --set td3.hidden=[8] --set td3.batch_size=4 --set td3.start_steps=100"
              " --set run.eval_every=105 --set run.eval_episodes=1 --set trace.enabled=true"
              " --set trace.first_iteration=101 --set trace.iterations=2",
          &code);
  ASSERT_EQ(code, 0);
  EXPECT_NE(read(dir / "trace.vcd").find("$enddefinitions"), std::string::npos);
}

// The VCD's signals (scope.name, the top scope left out) and its value changes, in file order.
struct Vcd {
  std::map<std::string, std::string> ids;  // signal -> identifier
  std::string timescale;
  struct Change {
    int64_t time;
    std::string id, value;  // value: "0"/"1", or a vector's binary digits
  };
  std::vector<Change> changes;
};

Vcd read_vcd(const fs::path& path) {
  Vcd v;
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::string line;
  std::vector<std::string> scopes;
  bool in_timescale = false;
  while (std::getline(in, line) && line.find("$enddefinitions") == std::string::npos) {
    std::istringstream w(line);
    std::string tag;
    w >> tag;
    if (tag == "$timescale") in_timescale = true;
    if (in_timescale && tag != "$timescale" && tag != "$end")
      v.timescale = tag + line.substr(line.find(tag) + tag.size());
    if (tag == "$end") in_timescale = false;
    if (tag == "$scope") {
      std::string kind, name;
      w >> kind >> name;
      scopes.push_back(name);
    }
    if (tag == "$upscope") scopes.pop_back();
    if (tag == "$var") {
      std::string kind, width, id, name, path;
      w >> kind >> width >> id >> name;
      for (size_t i = 1; i < scopes.size(); ++i) path += scopes[i] + ".";  // below SystemC
      v.ids[path + name] = id;
    }
  }
  int64_t now = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '$') continue;
    if (line[0] == '#') {
      now = std::stoll(line.substr(1));
    } else if (line[0] == 'b') {
      const size_t space = line.find(' ');
      v.changes.push_back({now, line.substr(space + 1), line.substr(1, space - 1)});
    } else {
      v.changes.push_back({now, line.substr(1), line.substr(0, 1)});
    }
  }
  return v;
}

TEST(SystemC, WritesAVcdOfTheChosenWindowWithItsSaveFileAndTraceEvents) {
  const fs::path dir = fresh("trace");
  const fs::path vcd = dir / "window.vcd";
  const cli::Result r =
      cli::run(std::string("--log-level info run --env hopper --variant bfp12_ts1 --steps 320 "
                           "--out ") +
               (dir / "run").string() +
               " --set td3.hidden=[16,16] --set td3.critic.shared_width=20"
               " --set td3.critic.subset=12 --set td3.batch_size=16 --set td3.start_steps=300"
               " --set run.eval_every=320 --set run.eval_episodes=1 --set env.host_step_us=50"
               " --set trace.enabled=true"
               " --set trace.first_iteration=305 --set trace.iterations=4 --set trace.path=" +
               vcd.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string& out = r.err;
  const std::string stem = (dir / "window").string();
  EXPECT_NE(out.find("[info] run: trace in " + vcd.string() + " (gtkwave " + stem +
                     ".gtkw; Perfetto or chrome://tracing: " + stem + ".json)"),
            std::string::npos)
      << out;
  const Vcd v = read_vcd(vcd);
  EXPECT_NE(v.timescale.find("1 ps"), std::string::npos) << v.timescale;
  const std::vector<std::string> units = {"systolic_array",
                                          "fp_bfp_converter",
                                          "loss_unit",
                                          "wuu",
                                          "lfsr_noise",
                                          "hbm_replay_buffer",
                                          "weight_buffer",
                                          "intermediate_buffer",
                                          "gradient_buffer",
                                          "pcie",
                                          "host"};
  for (const std::string& u : units) EXPECT_TRUE(v.ids.count(u + ".busy")) << u;
  for (const char* s :
       {"controller.phase", "controller.stage", "controller.op",
        "hbm_replay_buffer.bytes_in_flight", "pcie.bytes_in_flight", "weight_buffer.bytes",
        "intermediate_buffer.bytes", "gradient_buffer.bytes"}) {
    EXPECT_TRUE(v.ids.count(s)) << s;
  }
  // Value changes: times increase; the host is busy once per iteration for its 50 µs; each unit's
  // busy intervals.
  std::map<std::string, std::string> unit_of;  // identifier -> unit of a busy bit
  for (const std::string& u : units) unit_of[v.ids.at(u + ".busy")] = u;
  std::map<std::string, std::vector<std::pair<int64_t, int64_t>>> busy;
  std::map<std::string, int64_t> rose;
  std::map<uint64_t, int> stages;
  int64_t now = -1, first = -1;
  bool ordered = true;
  for (const Vcd::Change& c : v.changes) {
    ordered = ordered && c.time >= now;
    now = c.time;
    if (c.time > 0 && first < 0) first = c.time;
    if (unit_of.count(c.id)) {
      const std::string& u = unit_of[c.id];
      if (c.value == "1") rose[u] = c.time;
      if (c.value == "0" && rose.count(u)) busy[u].push_back({rose[u], c.time});
    }
    if (c.id == v.ids.at("controller.stage")) ++stages[std::stoull(c.value, nullptr, 2)];
  }
  EXPECT_TRUE(ordered);
  EXPECT_GT(now, 0);
  EXPECT_EQ(busy["host"].size(), 4u);
  for (const auto& [start, end] : busy["host"]) EXPECT_EQ(end - start, 50000000) << "50 us in ps";
  EXPECT_GE(busy["systolic_array"].size(), 4u);
  for (uint64_t s = 1; s <= 14; ++s) EXPECT_TRUE(stages.count(s)) << "stage " << s;

  // The trace events (the trace-event format: metadata names each track, complete events have
  // a name, a start and a duration): per unit, the slices together cover what the VCD shows busy.
  const json events = json::parse(read(stem + ".json"));
  ASSERT_TRUE(events.contains("traceEvents"));
  std::map<int, std::string> tracks;
  std::map<std::string, std::vector<std::pair<int64_t, int64_t>>> slices;
  for (const json& e : events["traceEvents"]) {
    ASSERT_TRUE(e.contains("ph") && e.contains("pid") && e.contains("name")) << e;
    if (e["ph"] == "M" && e["name"] == "thread_name") tracks[e["tid"]] = e["args"]["name"];
  }
  for (const json& e : events["traceEvents"]) {
    if (e["ph"] != "X") continue;
    ASSERT_TRUE(e["ts"].is_number() && e["dur"].is_number() && e["tid"].is_number()) << e;
    EXPECT_GT(e["dur"].get<double>(), 0);
    const std::string unit = tracks.at(e["tid"].get<int>());
    EXPECT_EQ(e["args"]["unit"], unit);
    EXPECT_NEAR(e["ts"].get<double>() * 1e6, e["args"]["start_ps"].get<double>(), 1e-3 * 1e6);
    for (const char* arg : {"stage", "phase", "shape"}) EXPECT_TRUE(e["args"].contains(arg));
    if (unit == "systolic_array") {
      EXPECT_NE(std::string(e["name"]).find("_gemm"), std::string::npos) << e;
      EXPECT_NE(e["args"]["shape"], "") << e;
    }
    slices[unit].push_back({e["args"]["start_ps"], e["args"]["end_ps"]});
  }
  EXPECT_EQ(tracks.size(), units.size());
  for (const std::string& u : units) {
    std::vector<std::pair<int64_t, int64_t>> merged, s = slices[u];
    std::sort(s.begin(), s.end());
    for (const auto& iv : s) {
      if (!merged.empty() && iv.first <= merged.back().second) {
        merged.back().second = std::max(merged.back().second, iv.second);
      } else {
        merged.push_back(iv);
      }
    }
    EXPECT_EQ(merged, busy[u]) << u;
  }

  // The save file: every signal it shows is in the VCD; it starts at the window; coded values
  // through filters that name every code.
  std::ifstream gtkw(stem + ".gtkw");
  ASSERT_TRUE(gtkw);
  std::string line;
  int shown = 0;
  while (std::getline(gtkw, line)) {
    if (line.rfind("SystemC.", 0) == 0) {
      std::string name = line.substr(8);
      if (const size_t bracket = name.find('['); bracket != std::string::npos) name.resize(bracket);
      EXPECT_TRUE(v.ids.count(name)) << line;
      ++shown;
    }
    if (line.rfind("[timestart] ", 0) == 0) {
      EXPECT_EQ(std::stoll(line.substr(12)), first);
    }
  }
  EXPECT_EQ(shown, static_cast<int>(v.ids.size()));
  EXPECT_EQ(read(stem + ".stage.txt").rfind("0 none\n1 decision\n2 store\n", 0), 0u);
  EXPECT_NE(read(stem + ".phase.txt").find("\n8 host_step\n"), std::string::npos);
}

TEST(SystemC, ATraceWindowPastTheRunIsRefused) {
  cli::expect_refused(
      "estimate --env hopper -n 2 --cpu-iterations 0 --set trace.enabled=true "
      "--set trace.first_iteration=5000",
      "trace.first_iteration 5000: the window starts after the last step (the fill and "
      "iterations 258) and would trace nothing (allowed: 0 to 257)");
}

}  // namespace
}  // namespace td3sim
