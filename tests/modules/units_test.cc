// Testbenches of the memory, conversion, fp32, noise and PCIe units: function against the golden
// code (the replay buffer's own storage), cycle budgets against their closed forms.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "env_bridge/pcie_bridge.h"
#include "modules/units/bram_buffer.h"
#include "modules/units/fp_bfp_converter.h"
#include "modules/units/fp_unit.h"
#include "modules/units/hbm_replay_buffer.h"
#include "modules/units/lfsr_noise.h"
#include "modules/units/systolic_array.h"
#include "support/testbench.h"
#include "td3/optimizer.h"

namespace td3sim::modules {
namespace {

using sc_core::sc_time;
using testing_support::Shelled;
using testing_support::Testbench;

const KernelClock kClock(ClockDomain(160.0));

sc_time cycles(uint64_t n) {
  return sc_time::from_value(n * 6250);  // 160 MHz
}

void memory_access(tlm::tlm_generic_payload& p, tlm::tlm_command command, unsigned int bytes,
                   unsigned char* data = nullptr, uint64_t address = 0) {
  p.set_command(command);
  p.set_address(address);
  p.set_data_ptr(data);
  p.set_data_length(bytes);
  p.set_streaming_width(bytes);
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
}

// Stored as pe_format, values move packed: 1000 bytes are 250 fp32 values; at 13 bits two go to a
// 32-bit port word (125 words, 32 cycles over 4 ports, 500 bytes moved), at 8 bits four (63
// words), at 25 bits one (250 words, as fp32).
TEST(BramBuffer, PackedValuesMoveSeveralToAPortWord) {
  Testbench tb("tb", 3);
  std::vector<std::unique_ptr<Shelled<BramBuffer>>> buffers;
  for (int bits : {13, 8, 25}) {
    BramConfig c{64, 32, 4, 2};
    c.stored_as = StoredAs::pe_format;
    c.value_bits = bits;
    buffers.push_back(
        std::make_unique<Shelled<BramBuffer>>(kClock, "packed" + std::to_string(bits), c));
    tb.sockets[buffers.size() - 1].bind(buffers.back()->socket);
  }
  std::vector<sc_time> reads;
  tb.run([&] {
    for (int i = 0; i < 3; ++i) {
      tlm::tlm_generic_payload r;
      memory_access(r, tlm::TLM_READ_COMMAND, 1000);
      reads.push_back(tb.transport(i, r));
    }
  });
  EXPECT_EQ(reads, (std::vector<sc_time>{cycles(2 + 32), cycles(2 + 16), cycles(2 + 63)}));
  EXPECT_EQ(buffers[0]->stats().action(Counter::bytes_read), 500u);
  EXPECT_EQ(buffers[1]->stats().action(Counter::bytes_read), 252u);
  EXPECT_EQ(buffers[2]->stats().action(Counter::bytes_read), 1000u);
}

TEST(BramBuffer, MovesWordsThroughItsPortsAndRefusesWhatDoesNotFit) {
  Testbench tb("tb", 1);
  Shelled<BramBuffer> bram(kClock, "weight_buffer", BramConfig{64, 32, 4, 2});
  tb.sockets[0].bind(bram.socket);
  sc_time read, write;
  tb.run([&] {
    tlm::tlm_generic_payload r, w;
    memory_access(r, tlm::TLM_READ_COMMAND, 1000);
    read = tb.transport(0, r);  // 250 words over 4 ports: 63 cycles after 2 of latency
    EXPECT_EQ(r.get_response_status(), tlm::TLM_OK_RESPONSE);
    memory_access(w, tlm::TLM_WRITE_COMMAND, 16);
    write = tb.transport(0, w);
  });
  EXPECT_EQ(read, cycles(2 + 63));
  EXPECT_EQ(write, cycles(2 + 1));
  EXPECT_EQ(bram.stats().action(Counter::bytes_read), 1000u);
  EXPECT_EQ(bram.stats().action(Counter::bytes_written), 16u);
  EXPECT_EQ(bram.stats().busy_cycles(), 65u + 3u);
  // 64 KiB of 32-bit words in 2 banks of 8192 words: 2 · 1 · 8 BRAM36.
  EXPECT_EQ(bram.bram36(), 16);
  bram.reserve("actor", 60 * 1024);
  try {
    bram.reserve("critic", 8 * 1024);
    FAIL() << "must not fit";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("region 'critic' of 8192 bytes does not fit"),
              std::string::npos)
        << e.what();
  }
  bram.fill(1000);
  EXPECT_EQ(bram.occupancy_bytes(), 60 * 1024 + 1000);
  bram.drain();
  EXPECT_EQ(bram.peak_bytes(), 60 * 1024 + 1000);
}

TEST(HbmReplayBuffer, StoresTransitionsInTheAgentsBufferAndTimesSamples) {
  td3::ReplayBuffer replay(100, 3, 2);
  Testbench tb("tb", 1);
  HbmConfig config;  // 32 channels of 32 bytes per cycle, 64 cycles of latency
  Shelled<HbmReplayBuffer> hbm(kClock, "hbm", config, UnitContext{100, 3, 2, &replay});
  HbmConfig tiny = config;
  tiny.capacity_gib = 0.001;  // 1 MiB, less than 1000 transitions of 2001 words (8 MB)
  EXPECT_THROW(HbmReplayBuffer("small", tiny, UnitContext{1000, 1000, 1000, nullptr}),
               std::invalid_argument);
  tb.sockets[0].bind(hbm.socket);
  std::vector<float> t = {1, 2, 3, 4, 5, 6, 7, 8, 9, 1};  // s, a, r, s', terminated
  std::vector<float> s2_back(3);
  sc_time write, sample;
  tb.run([&] {
    tlm::tlm_generic_payload w, d;
    memory_access(w, tlm::TLM_WRITE_COMMAND, 40, reinterpret_cast<unsigned char*>(t.data()));
    write = tb.transport(0, w);
    EXPECT_EQ(w.get_response_status(), tlm::TLM_OK_RESPONSE);
    // Debug access: s' of transition 0 lives in the fourth region, after s, a and r.
    const uint64_t s2_address = (100 * 3 + 100 * 2 + 100 * 1) * sizeof(float);
    memory_access(d, tlm::TLM_READ_COMMAND, 12, reinterpret_cast<unsigned char*>(s2_back.data()),
                  s2_address);
    EXPECT_EQ(tb.sockets[0]->transport_dbg(d), 12u);
    OpPayload op;
    op.ext().kind = OpExtension::Kind::sample;
    op.ext().sample = {256, 40};
    sample = tb.transport(0, op.payload());
  });
  EXPECT_EQ(replay.size(), 1);
  EXPECT_EQ(replay.r()[0], 6.0f);
  EXPECT_EQ(replay.terminated()[0], 1.0f);
  EXPECT_EQ(s2_back, (std::vector<float>{7, 8, 9}));
  EXPECT_EQ(write, cycles(64 + 2));                // 40 bytes on one channel
  EXPECT_EQ(sample, cycles(64 + (256 / 32) * 2));  // 8 transitions per channel, 2 beats each
  EXPECT_EQ(hbm.stats().action(Counter::bytes_read), 256u * 40u);
}

TEST(ComputeUnits, ConverterFpUnitsAndNoiseMeetTheirClosedForms) {
  Testbench tb("tb", 4);
  Shelled<FpBfpConverter> converter(kClock, "converter", ConverterConfig{16, 4});
  Shelled<FpUnit> wuu(kClock, "wuu", FpUnitConfig{2, 1, 1, 1, 12});  // the paper's WUU
  Shelled<FpUnit> wide(kClock, "wide", FpUnitConfig{2, 1, 1, 8, 12});
  Shelled<LfsrNoise> noise(kClock, "noise", NoiseConfig{16, 2, 12});
  tb.sockets[0].bind(converter.socket);
  tb.sockets[1].bind(wuu.socket);
  tb.sockets[2].bind(wide.socket);
  tb.sockets[3].bind(noise.socket);
  const td3::FpOp rmsprop = td3::optimizer_op(td3::OptimizerConfig{}, td3::Net::critic, 1000);
  std::vector<sc_time> d;
  tb.run([&] {
    OpPayload op;
    op.ext().kind = OpExtension::Kind::convert;
    op.ext().elements = 1000;
    d.push_back(tb.transport(0, op.payload()));
    op.ext().kind = OpExtension::Kind::fp;
    op.ext().fp = rmsprop;
    d.push_back(tb.transport(1, op.payload()));
    d.push_back(tb.transport(2, op.payload()));
    op.ext().kind = OpExtension::Kind::noise;
    op.ext().noise = {3, 256, 768};
    d.push_back(tb.transport(3, op.payload()));
  });
  EXPECT_EQ(d[0], cycles(4 + 63));  // 1000 values, 16 per cycle
  // RMSprop: 4 multiplies on 2 multipliers, 3 adds on 1 adder, 2 specials on 1 unit: 3 cycles.
  EXPECT_EQ(d[1], cycles(12 + 1000 * 3));
  EXPECT_EQ(d[2], cycles(12 + 125 * 3));  // 8 lanes
  EXPECT_EQ(wuu.stats().action(Counter::fp32_multiplies), 4000u);
  EXPECT_EQ(d[3], cycles((3 + 256 * 2 + 768 * 12 + 15) / 16));
}

// A cost table of the test's own (the shipped one is configs/hw/costs/resources.yaml, which the
// config tests load): the formulas are under test here, not the table's values.
ResourceCosts test_costs() {
  ResourceCosts c;
  c.dsp_a_bits = 27;  // DSP48E2: signed 27 × 18
  c.dsp_b_bits = 18;
  c.fp32_multiplier = {200, 100, 0, 3};
  c.fp32_adder = {350, 250, 0, 2};
  c.fp32_special = {800, 900, 0, 0};
  c.pe_ff_per_bit = 3;
  c.pe_ff_base = 50;
  c.pe_lut_per_bit = 6;
  c.pe_lut_base = 30;
  c.fp32_pe_ff = 96;
  c.fabric_multiplier_lut_per_bit2 = 1.0;
  c.fabric_multiplier_ff_per_bit2 = 0.5;
  c.converter_ff_per_lane = 70;
  c.converter_lut_per_lane = 120;
  c.noise_ff_per_word = 20;
  c.noise_lut_per_word = 10;
  c.controller_ff = 6000;
  c.controller_lut = 9000;
  c.shell = {120000, 90000, 160, 4};
  return c;
}

TEST(Resources, PesTakeTheDspsTheirMantissasNeed) {
  const ResourceCosts c = test_costs();
  const EnergyCosts no_energy;  // resources only
  auto with = [&](const numerics::NumberFormat& pe) { return Costing{c, no_energy, pe}; };
  ArrayConfig config;  // 16×16
  SystolicArray array("array", config);
  auto dsp_per_pe = [&](int m) {
    numerics::NumberFormat f;
    f.kind = numerics::Kind::bfp;
    f.mantissa_bits = m;
    return array.resources(with(f)).dsp / 256;
  };
  // Signed (m+1)-bit operands on the 27×18 multiplier.
  EXPECT_EQ(dsp_per_pe(12), 1);
  EXPECT_EQ(dsp_per_pe(17), 1);
  EXPECT_EQ(dsp_per_pe(18), 2);
  EXPECT_EQ(dsp_per_pe(24), 2);
  // fp32 PEs: a multiplier (3) and an adder (2) each, and the 16 columns' accumulating adders.
  EXPECT_EQ(array.resources(with(numerics::NumberFormat{})).dsp, 256 * (3 + 2) + 16 * 2);
  numerics::NumberFormat bfp12, bfp18;
  bfp12.kind = bfp18.kind = numerics::Kind::bfp;
  bfp12.mantissa_bits = 12;
  bfp18.mantissa_bits = 18;
  // Before any GEMM the accumulators are 2·13 bits wide (no K seen) and hold no sums: a BFP12 PE
  // on one DSP keeps its input passed right (13 bits at 3 FFs per bit) and 50 control FFs; each
  // column's accumulator adder has 26 bits of register at 3 FFs and 6 LUTs per bit.
  const Resources r12 = array.resources(with(bfp12));
  EXPECT_EQ(r12.ff, 256 * (3 * 13 + 50) + 16 * 3 * 26);
  EXPECT_EQ(r12.lut, 256 * 30 + 16 * 6 * 26);
  EXPECT_EQ(r12.bram36, 0);
  // A 19-bit product takes two slices: the partial sum (2·19 + log2 16 = 42 bits) leaves the DSPs.
  EXPECT_EQ(array.resources(with(bfp18)).ff, 256 * (3 * (19 + 42) + 50) + 16 * 3 * 38);
  ArrayConfig doubled = config;
  doubled.shape.double_buffer = true;
  doubled.count = 2;
  SystolicArray two("two", doubled);
  EXPECT_EQ(two.resources(with(bfp12)).ff, 512 * (3 * 13 + 50 + 3 * 13) + 32 * 3 * 26)
      << "a shadow weight register";
  // In fabric: the multiplier (1 LUT and 0.5 FF per bit-product), the 30-bit partial-sum adder
  // (6 LUTs per bit) and the weight, input and partial-sum registers.
  ArrayConfig fabric = config;
  fabric.dsp_share = 0;
  SystolicArray soft("soft", fabric);
  const Resources f12 = soft.resources(with(bfp12));
  EXPECT_EQ(f12.dsp, 0);
  EXPECT_EQ(f12.lut, 256 * (6 * 30 + 169 + 30) + 16 * 6 * 26);
  EXPECT_EQ(f12.ff, 256 * (3 * (13 + 13 + 30) + 0.5 * 169 + 50) + 16 * 3 * 26);
  FpUnit wuu("wuu", FpUnitConfig{2, 1, 1, 4, 12});
  EXPECT_EQ(wuu.resources(with({})).dsp, 4 * (2 * 3 + 2));
  BramBuffer bram("bram", BramConfig{64, 32, 4, 2});
  EXPECT_EQ(bram.resources(with({})).bram36, 16);
}

TEST(PcieBridge, ChargesLatencyPlusBytesOverBandwidthAroundTheTarget) {
  env::PcieConfig config{3, 16, 1.0, 1000};
  EXPECT_NEAR(env::pcie_bandwidth(config), 8e9 * 128 / 130 / 8 * 16, 1.0);  // 15.75 GB/s
  env::PcieLink link(config);
  env::PcieBridge bridge("pcie", link);
  EXPECT_EQ(link.transfer_ps(0), 1000000u);
  const double bandwidth = 8e9 * 128 / 130 / 8 * 16;
  EXPECT_NEAR(static_cast<double>(link.transfer_ps(1000000)), 1e6 + 1e6 / bandwidth * 1e12, 1.0);
  config.generation = 1;
  config.lanes = 1;
  EXPECT_NEAR(env::pcie_bandwidth(config), 2.5e9 * 0.8 / 8, 1e-3);  // 8b/10b

  // A target that takes 10 cycles: a write pays the link first, a read after.
  struct Target : sc_core::sc_module {
    tlm_utils::simple_target_socket<Target> socket{"socket"};
    std::vector<unsigned char> seen;
    explicit Target(sc_core::sc_module_name n) : sc_module(n) {
      socket.register_b_transport(this, &Target::b_transport);
    }
    void b_transport(tlm::tlm_generic_payload& p, sc_time& delay) {
      seen.assign(p.get_data_ptr(), p.get_data_ptr() + p.get_data_length());
      delay += cycles(10);
      p.set_response_status(tlm::TLM_OK_RESPONSE);
    }
  } target("target");
  bridge.socket.bind(target.socket);
  struct Host : sc_core::sc_module {
    SC_HAS_PROCESS(Host);
    env::PcieBridge& bridge;
    sc_time delay;
    Host(sc_core::sc_module_name n, env::PcieBridge& b) : sc_module(n), bridge(b) {
      SC_THREAD(run);
    }
    void run() {
      const float state[4] = {1, 2, 3, 4};
      bridge.write(0x10, state, sizeof state, delay);
    }
  } host("host", bridge);
  sc_core::sc_start();
  EXPECT_EQ(target.seen.size(), 16u);
  EXPECT_EQ(host.delay, sc_time::from_value(link.transfer_ps(16)) + cycles(10));
  EXPECT_EQ(link.link_ps(), link.transfer_ps(16));
  EXPECT_EQ(link.stats().action(modules::Counter::transfers), 1u);
}

}  // namespace
}  // namespace td3sim::modules
