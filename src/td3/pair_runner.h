#pragma once
// Runs two independent jobs at once: the second on one persistent worker thread, the first on
// the caller's, and returns when both are done (an exception in either is rethrown here). The
// golden agent uses it for the twin critics' heads, whose GEMMs and updates share no data, so
// the results are bit-identical to running them one after the other.

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace td3sim::td3 {

class PairRunner {
 public:
  PairRunner();
  ~PairRunner();
  PairRunner(const PairRunner&) = delete;
  PairRunner& operator=(const PairRunner&) = delete;

  void run(const std::function<void()>& first, const std::function<void()>& second);

 private:
  void work();

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void()>* job_ = nullptr;  // the worker's job, while one is pending
  bool finished_ = false, quit_ = false;
  std::exception_ptr error_;
  std::thread worker_;
};

// Runs f0 and f1 on `pair` at once, or one after the other without one.
template <class F0, class F1>
void run_both(PairRunner* pair, F0&& f0, F1&& f1) {
  if (!pair) {
    f0();
    f1();
    return;
  }
  pair->run(std::function<void()>(std::forward<F0>(f0)),
            std::function<void()>(std::forward<F1>(f1)));
}

}  // namespace td3sim::td3
