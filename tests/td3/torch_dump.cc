// Writes one full TD3 update of the golden agent for tests/td3/torch_crosscheck.py: the weights
// before, the batch and smoothing noise, and every network after (fp32, policy delay 1, so the
// critics, the actor and all targets move).  Usage: td3_torch_dump DIR TOPOLOGY
#include <cstdio>
#include <filesystem>
#include <string>

#include "io/npy.h"
#include "td3/agent.h"

namespace {

using td3sim::td3::Dense;
using td3sim::td3::Mat;

void save(const std::string& path, const Mat<float>& m) {
  td3sim::write_npy<float>(path, m.data(), {m.rows(), m.cols()});
}

void save_networks(td3sim::td3::Agent& agent, const std::string& dir, const std::string& tag) {
  auto dump = [&](const std::string& net, const std::vector<Dense<float>*>& layers) {
    for (size_t l = 0; l < layers.size(); ++l) {
      const std::string base = dir + "/" + tag + "_" + net + "_l" + std::to_string(l);
      save(base + "_w.npy", layers[l]->w);
      save(base + "_b.npy", layers[l]->b);
      if (tag == "after" && net.find("target") == std::string::npos) {  // the gradients used
        save(dir + "/grad_" + net + "_l" + std::to_string(l) + "_w.npy", layers[l]->dw);
        save(dir + "/grad_" + net + "_l" + std::to_string(l) + "_b.npy", layers[l]->db);
      }
    }
  };
  auto stack = [](td3sim::td3::Stack<float>& s) {
    std::vector<Dense<float>*> v;
    for (auto& d : s.layers()) v.push_back(&d);
    return v;
  };
  dump("actor", stack(agent.actor()));
  dump("actor_target", stack(agent.actor_target()));
  dump("critic", agent.critic().layers());
  dump("critic_target", agent.critic_target().layers());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: td3_torch_dump DIR separate|hs1\n");
    return 2;
  }
  const std::string dir = argv[1];
  const std::string topology = argv[2];
  std::filesystem::create_directories(dir);
  td3sim::td3::Td3Config c;  // reference hyperparameters, fp32, RMSprop
  c.policy_delay = 1;
  c.replay_capacity = 1024;
  if (topology == "hs1") c.critic = {td3sim::td3::Topology::hs, 1, 300, 300};
  const int obs = 11, act = 3, batch = c.batch_size;
  const float max_action = 1.0f;
  td3sim::td3::Agent agent(c, obs, act, max_action, 42);

  td3sim::numerics::Rng rng(7);
  auto random = [&](int rows, int cols, double lo, double hi) {
    Mat<float> m(rows, cols);
    for (Eigen::Index i = 0; i < m.size(); ++i)
      m.data()[i] = static_cast<float>(rng.uniform(lo, hi));
    return m;
  };
  td3sim::td3::Batch b;
  b.s = random(batch, obs, -2, 2);
  b.a = random(batch, act, -1, 1);
  b.r = random(batch, 1, -1, 3);
  b.s2 = random(batch, obs, -2, 2);
  b.not_done = Mat<float>::Ones(batch, 1);
  for (int i = 0; i < batch; i += 5) b.not_done(i, 0) = 0.0f;
  const Mat<float> smoothing = random(batch, act, -0.8, 0.8);

  save_networks(agent, dir, "before");
  save(dir + "/s.npy", b.s);
  save(dir + "/a.npy", b.a);
  save(dir + "/r.npy", b.r);
  save(dir + "/s2.npy", b.s2);
  save(dir + "/not_done.npy", b.not_done);
  save(dir + "/smoothing.npy", smoothing);
  const td3sim::td3::TrainInfo info = agent.train_on(b, smoothing);
  save_networks(agent, dir, "after");
  Mat<float> losses(1, 2);
  losses << info.critic_loss, info.actor_loss;
  save(dir + "/losses.npy", losses);
  return 0;
}
