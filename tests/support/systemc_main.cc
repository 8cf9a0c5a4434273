// The main of every test binary that links SystemC: SystemC's main() calls this sc_main, which
// runs the tests. Every SystemC warning, error or fatal becomes a test failure (infos are
// ignored), and each test runs in its own process (gtest_discover_tests), so each elaborates
// once.
#include <gtest/gtest.h>

#include <cstdlib>
#include <systemc>

namespace {

void fail_on_warnings(const sc_core::sc_report& r, const sc_core::sc_actions& actions) {
  if (r.get_severity() != sc_core::SC_INFO) {
    ADD_FAILURE() << "SystemC " << (r.get_severity() == sc_core::SC_WARNING ? "warning" : "error")
                  << " at " << sc_core::sc_time_stamp() << ": " << r.get_msg_type() << ": "
                  << r.get_msg();
  }
  sc_core::sc_report_handler::default_handler(
      r, actions & ~static_cast<sc_core::sc_actions>(sc_core::SC_DISPLAY | sc_core::SC_LOG));
}

}  // namespace

int sc_main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  sc_core::sc_report_handler::set_handler(fail_on_warnings);
  return RUN_ALL_TESTS();
}

int main(int argc, char** argv) {
  setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);
  return sc_core::sc_elab_and_sim(argc, argv);
}
