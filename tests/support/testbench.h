#pragma once
// A SystemC testbench: initiator sockets to bind to the units under test, and a thread that runs
// the test's body (so that b_transport and wait happen in a process), then stops the kernel.
// One Testbench, and one run(), per test process.
#include <functional>
#include <systemc>

#include "modules/unit_protocol.h"

namespace td3sim::testing_support {

class Testbench : public sc_core::sc_module {
 public:
  using Socket = modules::UnitInitiatorSocket<Testbench>;  // the units' own protocol
  sc_core::sc_vector<Socket> sockets;

  Testbench(sc_core::sc_module_name name, int sockets_wanted)
      : sc_module(name), sockets("socket", static_cast<size_t>(sockets_wanted)) {
    SC_HAS_PROCESS(Testbench);
    SC_THREAD(thread);
  }

  void run(const std::function<void()>& body) {
    body_ = body;
    sc_core::sc_start();
  }

  // One blocking transaction on socket i; returns the delay the target annotated.
  sc_core::sc_time transport(size_t i, tlm::tlm_generic_payload& p) {
    sc_core::sc_time delay = sc_core::SC_ZERO_TIME;
    sockets[i]->b_transport(p, delay);
    return delay;
  }

 private:
  void thread() {
    body_();
    sc_core::sc_stop();
  }
  std::function<void()> body_;
};

}  // namespace td3sim::testing_support
