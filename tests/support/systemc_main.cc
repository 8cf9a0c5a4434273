// The main of every test binary that links SystemC: SystemC's main() calls this sc_main, which
// runs the tests. Every SystemC warning, error or fatal becomes a test failure (infos are
// ignored). SystemC elaborates once per process, so each test runs in its own process
// (gtest_discover_tests); run directly, the binary stops at the first test that starts after the
// kernel has run, with one line that says how to run it.
#include <gtest/gtest.h>

#include <cstdio>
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

// Refuses a test that would elaborate a second time in this process.
class OneElaborationPerProcess : public testing::EmptyTestEventListener {
  void OnTestStart(const testing::TestInfo& test) override {
    if (sc_core::sc_get_status() == sc_core::SC_ELABORATION) return;
    std::fprintf(stderr,
                 "%s.%s: SystemC has already run in this process, and elaborates only once: run "
                 "one test per process (ctest does; or --gtest_filter=Suite.Name)\n",
                 test.test_suite_name(), test.name());
    std::fflush(stderr);
    std::_Exit(1);
  }
};

}  // namespace

int sc_main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  testing::UnitTest::GetInstance()->listeners().Append(new OneElaborationPerProcess);
  sc_core::sc_report_handler::set_handler(fail_on_warnings);
  return RUN_ALL_TESTS();
}

int main(int argc, char** argv) {
  setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);
  return sc_core::sc_elab_and_sim(argc, argv);
}
