#pragma once
// A SystemC testbench: initiator sockets to bind to the units under test, and a thread that runs
// the test's body (so that b_transport and wait happen in a process), then stops the kernel.
// One Testbench, and one run(), per test process.
#include <functional>
#include <string>
#include <systemc>
#include <utility>

#include "modules/kernel_clock.h"
#include "modules/unit_module.h"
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

// A unit's model in its SystemC shell, as the top builds it (modules/unit_module.h): the model's
// own interface, and the shell's socket to bind a testbench's socket to.
template <class Model>
class Shelled : public Model {
 public:
  template <class... Args>
  Shelled(const modules::ClockDomain& clock, const std::string& name, Args&&... args)
      : Model(name, std::forward<Args>(args)...), module_(name.c_str(), *this, clock) {}

 private:
  modules::UnitModule module_;

 public:
  modules::UnitTargetSocket<modules::UnitModule>& socket = module_.socket;
};

}  // namespace td3sim::testing_support
