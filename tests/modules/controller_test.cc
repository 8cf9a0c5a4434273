// Testbenches of the controller (stub units that count what reaches them, the real HBM replay
// buffer, a host initiator on its PCIe-facing socket) and of the tracer (a VCD read back).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <tlm_utils/simple_initiator_socket.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

#include "modules/controller.h"
#include "modules/tracer.h"
#include "modules/unit_module.h"
#include "modules/units/hbm_replay_buffer.h"

namespace td3sim::modules {
namespace {

using sc_core::sc_time;

const KernelClock kClock(ClockDomain(160.0));

// A unit that takes `cycles` for each op and records when what arrived.
struct StubUnit : sc_core::sc_module {
  UnitTargetSocket<StubUnit> socket{"socket"};
  uint64_t cycles;
  struct Seen {
    sc_time at;
    int kind;  // OpExtension::Kind, or -1 for a memory access
  };
  std::vector<Seen> seen;
  StubUnit(sc_core::sc_module_name n, uint64_t c) : sc_module(n), cycles(c) {
    socket.register_b_transport(this, &StubUnit::b_transport);
  }
  void b_transport(tlm::tlm_generic_payload& p, sc_time& delay) {
    OpExtension* op = nullptr;
    p.get_extension(op);
    seen.push_back({sc_core::sc_time_stamp() + delay, op ? static_cast<int>(op->kind) : -1});
    if (op) {
      op->cycles = cycles;
      delay += kClock.time(cycles);
    }
    p.set_response_status(tlm::TLM_OK_RESPONSE);
  }
};

// The host: a base-protocol initiator whose thread runs the test's body.
struct Host : sc_core::sc_module {
  tlm_utils::simple_initiator_socket<Host> socket{"socket"};
  std::function<void()> body;
  SC_HAS_PROCESS(Host);
  explicit Host(sc_core::sc_module_name n) : sc_module(n) { SC_THREAD(thread); }
  void thread() { body(); }
  // One request; returns its response status. The host's time moves on in the kernel.
  tlm::tlm_response_status request(tlm::tlm_command command, uint64_t address, void* data,
                                   unsigned int bytes) {
    tlm::tlm_generic_payload p;
    p.set_command(command);
    p.set_address(address);
    p.set_data_ptr(static_cast<unsigned char*>(data));
    p.set_data_length(bytes);
    p.set_streaming_width(bytes);
    p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    sc_time delay = sc_core::SC_ZERO_TIME;
    socket->b_transport(p, delay);
    wait(delay);
    return p.get_response_status();
  }
};

td3::Td3Config tiny_agent() {
  td3::Td3Config c;
  c.hidden = {4};
  c.batch_size = 4;
  c.start_steps = 0;
  c.replay_capacity = 64;
  return c;
}

// A controller with stubs for every unit but HBM, and its host.
struct Bench {
  td3::Agent agent{tiny_agent(), 3, 2, 1.0f, 7};
  td3::AgentDatapath datapath{agent};
  std::vector<std::unique_ptr<StubUnit>> stubs;
  HbmReplayBuffer hbm;
  UnitModule hbm_module;
  Controller controller;
  Host host;
  std::vector<float> action = std::vector<float>(2);
  sc_time action_at, fence_at;

  Bench(const std::string& name, Flow flow,
        WeightUpdate weight_update = WeightUpdate::after_backprop)
      : hbm(name + "_hbm", HbmConfig{},
            UnitContext{agent.replay().capacity(), 3, 2, &agent.replay()}),
        hbm_module((name + "_hbm").c_str(), hbm, kClock),
        controller((name + "_controller").c_str(), datapath, kClock, nullptr, false, flow,
                   weight_update),
        host((name + "_host").c_str()) {
    for (int u = 0; u < kUnitCount; ++u) {
      if (static_cast<Unit>(u) == Unit::hbm_replay_buffer) {
        stubs.push_back(nullptr);
        controller.units[u].bind(hbm_module.socket);
        continue;
      }
      const bool memory = static_cast<Unit>(u) >= Unit::weight_buffer;
      stubs.push_back(std::make_unique<StubUnit>(
          (name + "_" + unit_name(static_cast<Unit>(u))).c_str(), memory ? 0 : 10 + u));
      controller.units[u].bind(stubs.back()->socket);
    }
    host.socket.bind(controller.host);
  }
  StubUnit& unit(Unit u) { return *stubs[static_cast<size_t>(u)]; }

  void store(int i) {
    float t[10] = {0.1f * i, 0.2f, 0.3f, 0.5f, -0.5f, 1.0f, 0.4f, 0.5f, 0.6f, 0.0f};
    ASSERT_EQ(host.request(tlm::TLM_WRITE_COMMAND, Controller::kTransition, t, sizeof t),
              tlm::TLM_OK_RESPONSE);
  }
  void train() {
    uint32_t go = 1;
    ASSERT_EQ(host.request(tlm::TLM_WRITE_COMMAND, Controller::kTrain, &go, 4),
              tlm::TLM_OK_RESPONSE);
  }
  void decide() {
    float s[3] = {0.25f, -0.5f, 0.75f};
    ASSERT_EQ(host.request(tlm::TLM_WRITE_COMMAND, Controller::kState, s, sizeof s),
              tlm::TLM_OK_RESPONSE);
    ASSERT_EQ(host.request(tlm::TLM_READ_COMMAND, Controller::kAction, action.data(), 8),
              tlm::TLM_OK_RESPONSE);
    action_at = sc_core::sc_time_stamp();
  }
  void fence() {
    uint32_t status = 1;
    ASSERT_EQ(host.request(tlm::TLM_READ_COMMAND, Controller::kFence, &status, 4),
              tlm::TLM_OK_RESPONSE);
    fence_at = sc_core::sc_time_stamp();
  }
};

uint64_t sum(const std::array<uint64_t, td3::kStageCount>& stages) {
  uint64_t n = 0;
  for (uint64_t c : stages) n += c;
  return n;
}

TEST(ControllerTestbench, SequentialRequestsBlockAndEveryOpReachesItsUnit) {
  Bench b("seq", Flow::sequential);
  b.host.body = [&] {
    for (int i = 0; i < 5; ++i) b.store(i);
    // HBM: 64 cycles of latency + 40 bytes over 32 per cycle, each store waited for.
    EXPECT_EQ(sc_core::sc_time_stamp(), kClock.time(5 * 66));
    const sc_time before = sc_core::sc_time_stamp();
    b.train();
    // The host waited for the whole iteration: every cycle is in a stage.
    EXPECT_EQ(kClock.cycles(sc_core::sc_time_stamp() - before),
              sum(b.controller.stage_cycles()) - 5 * 66);
    b.fence();
    EXPECT_EQ(b.fence_at, sc_core::sc_time_stamp());  // nothing was left to wait for
    // Requests the controller does not know, or of the wrong size, are refused.
    float junk[3] = {};
    EXPECT_EQ(b.host.request(tlm::TLM_WRITE_COMMAND, 0x9000, junk, sizeof junk),
              tlm::TLM_ADDRESS_ERROR_RESPONSE);
    EXPECT_EQ(b.host.request(tlm::TLM_WRITE_COMMAND, Controller::kTransition, junk, sizeof junk),
              tlm::TLM_ADDRESS_ERROR_RESPONSE);
    EXPECT_EQ(b.host.request(tlm::TLM_READ_COMMAND, Controller::kAction, junk, 4),
              tlm::TLM_ADDRESS_ERROR_RESPONSE);
    sc_core::sc_stop();
  };
  sc_core::sc_start();
  EXPECT_EQ(b.agent.iterations(), 1);
  auto count = [&](Unit u, OpExtension::Kind k) {
    int n = 0;
    for (const StubUnit::Seen& s : b.unit(u).seen) n += s.kind == static_cast<int>(k);
    return n;
  };
  // One critic-only iteration of a [4] actor and twin [4] critics: FW of π' (2 layers), Q1' Q2'
  // and Q1 Q2 (2 each), critics' BP (2 gradients and 1 delta each).
  EXPECT_EQ(count(Unit::systolic_array, OpExtension::Kind::gemm), 2 + 4 + 4 + 6);
  EXPECT_EQ(count(Unit::loss_unit, OpExtension::Kind::fp), 1);
  EXPECT_EQ(count(Unit::wuu, OpExtension::Kind::fp), 1);
  EXPECT_EQ(count(Unit::lfsr_noise, OpExtension::Kind::noise), 1);
  EXPECT_EQ(b.hbm.stats().action(Counter::bytes_written), 5u * 40);
  EXPECT_EQ(b.hbm.stats().action(Counter::bytes_read), 4u * 40);
  EXPECT_FALSE(b.unit(Unit::intermediate_buffer).seen.empty());
}

// Two controllers in one elaboration, one per flow, with equal agents: the overlapped one posts
// training, serves the decision inside it, and ends at the same time with the same action.
TEST(ControllerTestbench, OverlappedTrainIsPostedAndTheDecisionWaitsForASettledActor) {
  Bench seq("seq", Flow::sequential), ovl("ovl", Flow::overlapped);
  for (Bench* b : {&seq, &ovl}) {
    b->host.body = [b] {
      for (int i = 0; i < 5; ++i) b->store(i);
      const sc_time posted = sc_core::sc_time_stamp();
      b->train();  // iteration 1 leaves the actor alone (policy_delay 2)
      if (b->controller.flow() == Flow::overlapped) {
        EXPECT_EQ(sc_core::sc_time_stamp(), posted);
      }
      b->decide();
      b->fence();
    };
  }
  sc_core::sc_start();
  EXPECT_EQ(seq.action, ovl.action);
  EXPECT_LT(ovl.action_at, seq.action_at);
  EXPECT_EQ(ovl.fence_at, seq.action_at);  // the same work, the decision moved inside training
  EXPECT_EQ(seq.controller.stage_cycles(), ovl.controller.stage_cycles());
}

TEST(ControllerTestbench, InAnIterationThatStepsTheActorTheDecisionWaitsForTargetSync) {
  Bench b("ovl", Flow::overlapped);
  b.host.body = [&] {
    for (int i = 0; i < 5; ++i) b.store(i);
    b.train();
    b.fence();
    b.train();  // iteration 2 steps the actor
    b.decide();
    b.fence();
  };
  sc_core::sc_start();
  // The WUU's ops of iteration 2: critic_wu, actor_wu, target_sync; the decision's GEMMs come
  // after the actor's update and before the target update.
  const std::vector<StubUnit::Seen>& wuu = b.unit(Unit::wuu).seen;
  ASSERT_EQ(wuu.size(), 4u);
  const std::vector<StubUnit::Seen>& array = b.unit(Unit::systolic_array).seen;
  const sc_time decision_gemm = array[array.size() - 2].at;  // the decision's two layers are last
  EXPECT_GT(decision_gemm, wuu[2].at);
  EXPECT_LT(decision_gemm, wuu[3].at);
  EXPECT_LT(b.action_at, b.fence_at);
}

// Layerwise weight update, against closed forms: every stub GEMM takes 10 cycles and every WUU
// op 13. A critic's BP is gradient(L2), delta(L2) (the last read of W2), gradient(L1) (no delta
// below the first layer), for Q1 then Q2; from the BP's start t0:
//   Q1: g(L2) 0–10, d(L2) 10–20, g(L1) 20–30;  Q2: g(L2) 30–40, d(L2) 40–50, g(L1) 50–60.
// The WUU takes each layer once BP is done with it, in that order, one at a time: Q1's L2 at 20
// (after its delta, not at 10), Q1's L1 at 33 (free then), Q2's L2 at 50, Q2's L1 at 63; the WU
// stage waits from 60 to 76. The agent learns the same numbers as after the whole BP.
TEST(ControllerTestbench, LayerwiseUpdateStepsEachLayerOnceBpIsDoneWithIt) {
  Bench after("after", Flow::sequential),
      layerwise("layerwise", Flow::sequential, WeightUpdate::layerwise);
  for (Bench* b : {&after, &layerwise}) {
    b->host.body = [b] {
      for (int i = 0; i < 5; ++i) b->store(i);
      b->train();  // a critic-only iteration
      b->decide();
    };
  }
  sc_core::sc_start();
  EXPECT_EQ(after.action, layerwise.action);
  const sc_time t0 = layerwise.unit(Unit::systolic_array).seen[10].at;  // after 10 FW GEMMs
  std::vector<uint64_t> starts;
  for (const StubUnit::Seen& s : layerwise.unit(Unit::wuu).seen) {
    starts.push_back(kClock.cycles(s.at - t0));
  }
  EXPECT_EQ(starts, (std::vector<uint64_t>{20, 33, 50, 63}));
  EXPECT_EQ(after.unit(Unit::wuu).seen.size(), 1u);  // one op for both critics after their BP
  const auto wu = static_cast<size_t>(td3::Stage::critic_wu);
  EXPECT_EQ(after.controller.stage_cycles()[wu], 13u);
  EXPECT_EQ(layerwise.controller.stage_cycles()[wu], 76u - 60u);
  for (size_t s = 0; s < td3::kStageCount; ++s) {
    if (s == wu) continue;
    EXPECT_EQ(after.controller.stage_cycles()[s], layerwise.controller.stage_cycles()[s]) << s;
  }
}

TEST(TracerTestbench, ReplaysPostedChangesAtTheirTimesIntoAVcdAndWritesItsCompanions) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "td3sim_tracer_tb";
  std::filesystem::remove_all(dir);
  const std::string path = (dir / "t.vcd").string();
  std::vector<std::string> written;
  {
    Tracer tracer("tracer", path, {"array"},
                  {{"array", "bytes", {}}, {"control", "op", {"none", "gemm"}}}, {"control"});
    tracer.set_active(true);
    struct Poster : sc_core::sc_module {
      SC_HAS_PROCESS(Poster);
      Tracer& t;
      Poster(sc_core::sc_module_name n, Tracer& tr) : sc_module(n), t(tr) { SC_THREAD(run); }
      void run() {
        t.value(0, kClock.time(100), 7);  // posted first, later in time
        wait(kClock.time(10));
        t.value(1, kClock.time(20), 1);                          // the op: gemm
        t.busy(0, kClock.time(20), kClock.time(50), "4x4*4x4");  // posted later, earlier in time
        t.value(1, kClock.time(50), 0);
        wait(kClock.time(200));
        sc_core::sc_stop();
      }
    } poster("poster", tracer);
    sc_core::sc_start();
    written = tracer.close();
    EXPECT_EQ(tracer.window_start_ps(), 125000u);  // 20 cycles at 160 MHz
    EXPECT_EQ(tracer.window_end_ps(), 625000u);    // the value at 100
  }
  auto read = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string stem = (dir / "t").string();
  EXPECT_EQ(written, (std::vector<std::string>{stem + ".vcd", stem + ".gtkw", stem + ".op.txt",
                                               stem + ".json"}));
  const std::string vcd = read(path);
  // One scope per module, the signal's own name inside it.
  EXPECT_NE(vcd.find("$scope module array $end"), std::string::npos) << vcd;
  EXPECT_NE(vcd.find("$scope module control $end"), std::string::npos) << vcd;
  EXPECT_NE(vcd.find(" busy "), std::string::npos);
  EXPECT_NE(vcd.find(" bytes [63:0]"), std::string::npos);
  // Times in ps: the busy bit at 20 and 50 cycles, the value at 100, in that order.
  const size_t rise = vcd.find("#125000\n"), fall = vcd.find("#312500\n"),
               value = vcd.find("#625000\n");
  EXPECT_NE(rise, std::string::npos) << vcd;
  EXPECT_NE(fall, std::string::npos);
  EXPECT_NE(value, std::string::npos);
  EXPECT_LT(rise, fall);
  EXPECT_LT(fall, value);

  EXPECT_EQ(read(stem + ".op.txt"), "0 none\n1 gemm\n");
  // The save file: the window's start, its zoom (2^-zoom ps per pixel, 1000 pixels), the modules
  // in the order asked, decimal values, the op by name through its filter.
  const std::string gtkw = read(stem + ".gtkw");
  EXPECT_NE(gtkw.find("[dumpfile] \"" + std::filesystem::absolute(path).string() + "\"\n"),
            std::string::npos)
      << gtkw;
  EXPECT_NE(gtkw.find("[timestart] 125000\n"), std::string::npos) << gtkw;
  EXPECT_NE(gtkw.find("\n*-8.965784 -1 "), std::string::npos) << gtkw;  // -log2(500000 / 1000)
  const size_t control = gtkw.find("-control\n"), array = gtkw.find("-array\n");
  EXPECT_LT(control, array);
  EXPECT_NE(gtkw.find("@800200\n-control\n@2024\n^1 " +
                      std::filesystem::absolute(stem + ".op.txt").string() +
                      "\nSystemC.control.op[63:0]\n@1000200\n-control\n"),
            std::string::npos)
      << gtkw;
  EXPECT_NE(gtkw.find("@28\nSystemC.array.busy\n@24\nSystemC.array.bytes[63:0]\n"),
            std::string::npos)
      << gtkw;
  // The trace events: a track named for the unit, one slice with its op, shape and times.
  const nlohmann::json events = nlohmann::json::parse(read(stem + ".json"))["traceEvents"];
  int slices = 0;
  for (const nlohmann::json& e : events) {
    if (e["ph"] == "M" && e["name"] == "thread_name") {
      EXPECT_EQ(e["args"]["name"], "array");
    }
    if (e["ph"] != "X") continue;
    ++slices;
    EXPECT_EQ(e["name"], "gemm");
    EXPECT_EQ(e["tid"], 0);
    EXPECT_DOUBLE_EQ(e["ts"].get<double>(), 0.125);  // microseconds
    EXPECT_DOUBLE_EQ(e["dur"].get<double>(), 0.1875);
    EXPECT_EQ(e["args"]["shape"], "4x4*4x4");
    EXPECT_EQ(e["args"]["unit"], "array");
  }
  EXPECT_EQ(slices, 1);
}

}  // namespace
}  // namespace td3sim::modules
