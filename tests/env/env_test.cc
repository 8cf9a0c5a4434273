// The five environments against the v4 rules of shared/reference/mujoco_envs.md: dimensions,
// observation composition, reward terms on hand-set states, every termination bound on both
// sides, truncation, reset noise and determinism.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "env_bridge/environment.h"

namespace td3sim::env {
namespace {

std::unique_ptr<Environment> make(const std::string& name, double noise = -1.0) {
  EnvConfig c;
  c.name = name;
  if (noise >= 0) c.reset_noise_scale = noise;
  return Environment::make(c);
}

double above(double v) {
  return std::nextafter(v, HUGE_VAL);
}
double below(double v) {
  return std::nextafter(v, -HUGE_VAL);
}
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- dimensions ------------------------------------------------------------------------------

struct Dims {
  const char* name;
  int obs, act;
  double dt;
  double action_bound;
};

class Dimensions : public testing::TestWithParam<Dims> {};

TEST_P(Dimensions, MatchTheFactsSheet) {
  const Dims& d = GetParam();
  auto env = make(d.name);
  EXPECT_EQ(env->spec().obs_dim, d.obs);
  EXPECT_EQ(env->spec().act_dim, d.act);
  EXPECT_DOUBLE_EQ(env->dt(), d.dt);
  const auto obs = env->reset(0);
  EXPECT_EQ(static_cast<int>(obs.size()), d.obs);
  const auto step = env->step(std::vector<double>(d.act, 0.1));
  EXPECT_EQ(static_cast<int>(step.obs.size()), d.obs);
  for (int i = 0; i < d.act; ++i) {
    EXPECT_EQ(env->action_low()[i], -d.action_bound);
    EXPECT_EQ(env->action_high()[i], d.action_bound);
  }
}

INSTANTIATE_TEST_SUITE_P(Envs, Dimensions,
                         testing::Values(Dims{"hopper", 11, 3, 0.008, 1},
                                         Dims{"half_cheetah", 17, 6, 0.05, 1},
                                         Dims{"walker2d", 17, 6, 0.008, 1},
                                         Dims{"ant", 111, 8, 0.05, 1},
                                         Dims{"inverted_pendulum", 4, 1, 0.04, 3}),
                         [](const auto& info) { return std::string(info.param.name); });

// ---- observation composition -----------------------------------------------------------------

TEST(Observation, HopperDropsXAndClipsQvel) {
  auto env = make("hopper");
  env->set_state({3.0, 1.2, 0.1, -0.3, -0.4, 0.2}, {15.0, -12.0, 0.5, -0.5, 9.99, -10.5});
  EXPECT_EQ(env->observation(),
            (std::vector<double>{1.2, 0.1, -0.3, -0.4, 0.2, 10.0, -10.0, 0.5, -0.5, 9.99, -10.0}));
}

TEST(Observation, Walker2dDropsXAndClipsQvel) {
  auto env = make("walker2d");
  std::vector<double> qpos = {5, 1.1, 0.2, -0.1, -0.2, 0.3, -0.4, -0.5, 0.1};
  std::vector<double> qvel = {11, -1, 2, -3, 4, -5, 6, -20, 8};
  env->set_state(qpos, qvel);
  std::vector<double> expected(qpos.begin() + 1, qpos.end());
  for (double v : qvel) expected.push_back(std::clamp(v, -10.0, 10.0));
  EXPECT_EQ(env->observation(), expected);
}

TEST(Observation, HalfCheetahDoesNotClip) {
  auto env = make("half_cheetah");
  std::vector<double> qpos = {5, 0.1, 0.2, -0.1, -0.2, 0.3, -0.4, -0.5, 0.1};
  std::vector<double> qvel = {11, -1, 2, -3, 4, -5, 6, -20, 8};
  env->set_state(qpos, qvel);
  std::vector<double> expected(qpos.begin() + 1, qpos.end());
  expected.insert(expected.end(), qvel.begin(), qvel.end());
  EXPECT_EQ(env->observation(), expected);
}

TEST(Observation, AntHasQposFrom2QvelAndClippedContactForces) {
  auto env = make("ant");
  const auto obs0 = env->reset(3);
  const auto qpos = env->qpos();
  const auto qvel = env->qvel();
  for (int i = 0; i < 13; ++i) EXPECT_EQ(obs0[i], qpos[i + 2]);
  for (int i = 0; i < 14; ++i) EXPECT_EQ(obs0[13 + i], qvel[i]);
  for (int i = 27; i < 111; ++i) EXPECT_EQ(obs0[i], 0.0) << "reset obs has no contact forces";

  // After settling on the floor the ankle bodies carry contact forces.
  StepResult r;
  for (int k = 0; k < 20; ++k) r = env->step(std::vector<double>(8, 0.0));
  const mjData* d = env->data();
  double max_abs = 0.0;
  for (int i = 0; i < 84; ++i) {
    EXPECT_EQ(r.obs[27 + i], std::clamp(d->cfrc_ext[i], -1.0, 1.0));
    max_abs = std::max(max_abs, std::abs(r.obs[27 + i]));
  }
  EXPECT_GT(max_abs, 0.0);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(r.obs[27 + k], 0.0) << "the world body has no force";
}

TEST(Observation, InvertedPendulumIsQposThenQvel) {
  auto env = make("inverted_pendulum");
  env->set_state({0.3, -0.1}, {1.5, -2.5});
  EXPECT_EQ(env->observation(), (std::vector<double>{0.3, -0.1, 1.5, -2.5}));
}

// ---- reward terms on hand-set states ---------------------------------------------------------

struct RewardCase {
  const char* name;
  double w_forward, w_ctrl, healthy_reward;
  std::vector<double> qpos, qvel, action;
};

class Rewards : public testing::TestWithParam<RewardCase> {};

TEST_P(Rewards, DecomposeIntoTheV4Terms) {
  const RewardCase& c = GetParam();
  auto env = make(c.name);
  env->set_state(c.qpos, c.qvel);
  const double x_before = std::string(c.name) == "ant" ? env->data()->xpos[3] : c.qpos[0];
  const StepResult r = env->step(c.action);

  double sum_sq = 0.0;
  for (double a : c.action) sum_sq += a * a;
  const double x_after = std::string(c.name) == "ant" ? env->data()->xpos[3] : env->qpos()[0];
  EXPECT_EQ(r.info.x_position, x_after);
  EXPECT_DOUBLE_EQ(r.info.x_velocity, (x_after - x_before) / env->dt());
  EXPECT_NE(r.info.x_velocity, 0.0);
  EXPECT_DOUBLE_EQ(r.info.terms.forward, c.w_forward * r.info.x_velocity);
  EXPECT_DOUBLE_EQ(r.info.terms.ctrl_cost, c.w_ctrl * sum_sq);
  EXPECT_EQ(r.info.terms.healthy, c.healthy_reward);
  double contact = 0.0;
  if (std::string(c.name) == "ant") {
    for (int i = 0; i < 84; ++i)
      contact += std::pow(std::clamp(env->data()->cfrc_ext[i], -1., 1.), 2);
    contact *= 5e-4;
  }
  EXPECT_DOUBLE_EQ(r.info.terms.contact_cost, contact);
  EXPECT_DOUBLE_EQ(
      r.reward, c.w_forward * r.info.x_velocity + c.healthy_reward - c.w_ctrl * sum_sq - contact);
}

INSTANTIATE_TEST_SUITE_P(
    Envs, Rewards,
    testing::Values(
        RewardCase{
            "hopper", 1.0, 1e-3, 1.0, {0.5, 1.25, 0, 0, 0, 0}, {1, 0, 0, 0, 0, 0}, {0.5, -1, 2}},
        RewardCase{"walker2d",
                   1.0,
                   1e-3,
                   1.0,
                   {0.5, 1.25, 0, 0, 0, 0, 0, 0, 0},
                   {1, 0, 0, 0, 0, 0, 0, 0, 0},
                   {0.5, -0.5, 0.3, -0.2, 0.1, 0.9}},
        RewardCase{"half_cheetah",
                   1.0,
                   0.1,
                   0.0,
                   {0, 0, 0, 0, 0, 0, 0, 0, 0},
                   {2, 0, 0, 0, 0, 0, 0, 0, 0},
                   {0.5, -0.5, 0.3, -0.2, 0.1, 0.9}},
        RewardCase{"ant",
                   1.0,
                   0.5,
                   1.0,
                   {0, 0, 0.55, 1, 0, 0, 0, 0, 1, 0, -1, 0, -1, 0, 1},
                   {0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                   {0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8}},
        RewardCase{"inverted_pendulum", 0.0, 0.0, 1.0, {0, 0.01}, {0.1, 0}, {0.5}}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Rewards, AntPaysContactCostWhenStandingOnTheFloor) {
  auto env = make("ant", 0.0);
  env->reset(0);
  StepResult r;
  for (int k = 0; k < 30; ++k) r = env->step(std::vector<double>(8, 0.0));
  EXPECT_GT(r.info.terms.contact_cost, 0.0);
}

TEST(Rewards, CtrlCostUsesTheUnclippedAction) {
  auto env = make("hopper");
  env->reset(0);
  const StepResult r = env->step({3.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(r.info.terms.ctrl_cost, 1e-3 * 9.0);
  EXPECT_EQ(env->data()->ctrl[0], 3.0) << "the env copies the action; MuJoCo clamps internally";
}

TEST(Rewards, HealthyRewardIsPaidOnTheTerminatingStep) {
  auto env = make("hopper");
  env->set_state({0, 0.5, 0, 0, 0, 0}, std::vector<double>(6, 0.0));
  const StepResult r = env->step({0, 0, 0});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.terms.healthy, 1.0);
}

TEST(Rewards, WithoutTerminationAnUnhealthyRobotEarnsNoHealthyReward) {
  EnvConfig c;
  c.name = "hopper";
  c.terminate_when_unhealthy = false;
  auto env = Environment::make(c);
  env->set_state({0, 0.5, 0, 0, 0, 0}, std::vector<double>(6, 0.0));
  const StepResult r = env->step({0, 0, 0});
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.info.terms.healthy, 0.0);
}

// ---- termination bounds ----------------------------------------------------------------------

bool healthy_at(Environment& env, std::vector<double> qpos, std::vector<double> qvel) {
  env.set_state(qpos, qvel);
  return env.is_healthy();
}

TEST(Termination, HopperBoundsAreStrict) {
  auto env = make("hopper");
  const std::vector<double> v0(6, 0.0);
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, v0));
  EXPECT_FALSE(healthy_at(*env, {0, 0.7, 0, 0, 0, 0}, v0));
  EXPECT_TRUE(healthy_at(*env, {0, above(0.7), 0, 0, 0, 0}, v0));
  EXPECT_TRUE(healthy_at(*env, {0, 1e6, 0, 0, 0, 0}, v0)) << "no upper z bound";
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, 0.2, 0, 0, 0}, v0));
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, below(0.2), 0, 0, 0}, v0));
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, -0.2, 0, 0, 0}, v0));
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, above(-0.2), 0, 0, 0}, v0));
  // State range (-100, 100) on qpos[2:] and the unclipped qvel; qpos[0] is not checked.
  EXPECT_TRUE(healthy_at(*env, {1e3, 1.25, 0, 0, 0, 0}, v0));
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, 0, 100, 0, 0}, v0));
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, 0, below(100), 0, 0}, v0));
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, {100, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, {below(100), 0, 0, 0, 0, 0}));
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, {0, 0, 0, 0, 0, -100}));
  EXPECT_TRUE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, {0, 0, 0, 0, 0, above(-100)}));
  EXPECT_FALSE(healthy_at(*env, {0, 1.25, 0, 0, 0, 0}, {0, kNaN, 0, 0, 0, 0}));
}

TEST(Termination, Walker2dBoundsAreStrictAndHaveNoStateRange) {
  auto env = make("walker2d");
  const std::vector<double> v0(9, 0.0);
  auto at = [&](double z, double angle, std::vector<double> qvel) {
    return healthy_at(*env, {0, z, angle, 0, 0, 0, 0, 0, 0}, qvel);
  };
  EXPECT_TRUE(at(1.25, 0, v0));
  EXPECT_FALSE(at(0.8, 0, v0));
  EXPECT_TRUE(at(above(0.8), 0, v0));
  EXPECT_FALSE(at(2.0, 0, v0));
  EXPECT_TRUE(at(below(2.0), 0, v0));
  EXPECT_FALSE(at(1.25, 1.0, v0));
  EXPECT_TRUE(at(1.25, below(1.0), v0));
  EXPECT_FALSE(at(1.25, -1.0, v0));
  EXPECT_TRUE(at(1.25, above(-1.0), v0));
  EXPECT_TRUE(at(1.25, 0, std::vector<double>(9, 1e4))) << "v4 walker has no state range";
}

TEST(Termination, AntZBoundIsInclusiveAndStateMustBeFinite) {
  auto env = make("ant");
  const std::vector<double> v0(14, 0.0);
  auto at = [&](double z, std::vector<double> qvel) {
    return healthy_at(*env, {0, 0, z, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}, qvel);
  };
  EXPECT_TRUE(at(0.5, v0));
  EXPECT_TRUE(at(0.2, v0));
  EXPECT_FALSE(at(below(0.2), v0));
  EXPECT_TRUE(at(1.0, v0));
  EXPECT_FALSE(at(above(1.0), v0));
  std::vector<double> bad = v0;
  bad[7] = kNaN;
  EXPECT_FALSE(at(0.5, bad));
  bad[7] = HUGE_VAL;
  EXPECT_FALSE(at(0.5, bad));
}

TEST(Termination, InvertedPendulumAngleBoundIsInclusive) {
  auto env = make("inverted_pendulum");
  EXPECT_TRUE(healthy_at(*env, {0, 0.2}, {0, 0}));
  EXPECT_FALSE(healthy_at(*env, {0, above(0.2)}, {0, 0}));
  EXPECT_TRUE(healthy_at(*env, {0, -0.2}, {0, 0}));
  EXPECT_FALSE(healthy_at(*env, {0, below(-0.2)}, {0, 0}));
  EXPECT_FALSE(healthy_at(*env, {0, 0}, {kNaN, 0}));
}

TEST(Termination, HalfCheetahNeverTerminates) {
  auto env = make("half_cheetah");
  env->set_state({0, -5, 3.0, 0, 0, 0, 0, 0, 0}, std::vector<double>(9, 50.0));
  EXPECT_TRUE(env->is_healthy());
  EXPECT_FALSE(env->step(std::vector<double>(6, 0.0)).terminated);
}

TEST(Termination, UnattendedPendulumFallsAndTerminates) {
  auto env = make("inverted_pendulum");
  env->reset(0);
  env->set_state({0, 0.01}, {0, 0});
  int steps = 0;
  StepResult r;
  do {
    r = env->step({0.0});
    ++steps;
  } while (!r.terminated && steps < 1000);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_GT(std::abs(env->qpos()[1]), 0.2);
  EXPECT_LT(steps, 100);
}

// ---- truncation ------------------------------------------------------------------------------

TEST(Truncation, HappensOnStep1000AndIsNotTermination) {
  auto env = make("half_cheetah");
  env->reset(0);
  for (int k = 1; k <= 1000; ++k) {
    const StepResult r = env->step(std::vector<double>(6, 0.0));
    ASSERT_FALSE(r.terminated);
    ASSERT_EQ(r.truncated, k == 1000) << "step " << k;
  }
  env->reset();
  EXPECT_FALSE(env->step(std::vector<double>(6, 0.0)).truncated) << "reset restarts the count";
}

TEST(Truncation, FollowsMaxEpisodeSteps) {
  EnvConfig c;
  c.name = "ant";
  c.max_episode_steps = 5;
  auto env = Environment::make(c);
  env->reset(0);
  for (int k = 1; k <= 5; ++k) EXPECT_EQ(env->step(std::vector<double>(8, 0.0)).truncated, k == 5);
}

// ---- reset noise -----------------------------------------------------------------------------

struct NoiseStats {
  double mean = 0, var = 0, min = HUGE_VAL, max = -HUGE_VAL;
};

NoiseStats stats(const std::vector<double>& v) {
  NoiseStats s;
  for (double x : v) s.mean += x, s.min = std::min(s.min, x), s.max = std::max(s.max, x);
  s.mean /= v.size();
  for (double x : v) s.var += (x - s.mean) * (x - s.mean);
  s.var /= v.size() - 1;
  return s;
}

// Collects qpos - qpos0 and qvel over many resets (all coordinates pooled).
void reset_samples(Environment& env, int resets, std::vector<double>& dq, std::vector<double>& dv) {
  const mjModel* m = env.model();
  env.reset(123);
  for (int n = 0; n < resets; ++n) {
    if (n > 0) env.reset();
    const auto q = env.qpos();
    const auto v = env.qvel();
    for (int i = 0; i < m->nq; ++i) dq.push_back(q[i] - m->qpos0[i]);
    dv.insert(dv.end(), v.begin(), v.end());
  }
}

TEST(ResetNoise, HopperQposAndQvelAreUniform) {
  auto env = make("hopper");
  std::vector<double> dq, dv;
  reset_samples(*env, 4000, dq, dv);
  const double s = 5e-3;
  for (const auto* v : {&dq, &dv}) {
    const NoiseStats st = stats(*v);
    EXPECT_GE(st.min, -s);
    EXPECT_LT(st.max, s);
    EXPECT_GT(st.max, 0.99 * s);
    EXPECT_LT(st.min, -0.99 * s);
    EXPECT_NEAR(st.mean, 0.0, 5 * s / std::sqrt(3.0 * v->size()));
    EXPECT_NEAR(st.var, s * s / 3, 0.03 * s * s / 3);  // U(-s, s) has variance s^2/3
  }
}

TEST(ResetNoise, HalfCheetahQvelIsNormal) {
  auto env = make("half_cheetah");
  std::vector<double> dq, dv;
  reset_samples(*env, 4000, dq, dv);
  const double s = 0.1;
  const NoiseStats q = stats(dq);
  EXPECT_GE(q.min, -s);
  EXPECT_LT(q.max, s);
  EXPECT_NEAR(q.var, s * s / 3, 0.03 * s * s / 3);
  const NoiseStats v = stats(dv);
  EXPECT_NEAR(v.mean, 0.0, 5 * s / std::sqrt(dv.size()));
  EXPECT_NEAR(v.var, s * s, 0.03 * s * s);  // s * N(0, 1)
  EXPECT_GT(v.max, 3 * s) << "a normal has tails past the uniform's bound";
  // Fraction within one sigma: 0.6827 for a normal, 1.0 for U(-s, s) scaled to the same s.
  double inside = 0;
  for (double x : dv) inside += std::abs(x) < s;
  EXPECT_NEAR(inside / dv.size(), 0.6827, 0.01);
}

TEST(ResetNoise, AntPerturbsEveryQposIncludingTheQuaternion) {
  auto env = make("ant");
  std::vector<double> dq, dv;
  reset_samples(*env, 3000, dq, dv);
  const double s = 0.1;
  // The noise goes into all four quaternion components; mj_forward then normalises the
  // quaternion in qpos (as it does for Gymnasium's set_state), so it is a unit tilt.
  double tilted = 0;
  for (size_t n = 0; n < dq.size(); n += 15) {
    double norm2 = 0;
    for (int k = 0; k < 4; ++k) norm2 += std::pow((k == 0 ? 1.0 : 0.0) + dq[n + 3 + k], 2);
    EXPECT_NEAR(norm2, 1.0, 1e-12);
    tilted += std::abs(dq[n + 4]) > 0.01;
  }
  EXPECT_GT(tilted, 0.8 * dq.size() / 15);
  for (int i : {0, 1, 2, 7, 8, 9, 10, 11, 12, 13, 14}) {
    std::vector<double> coord;
    for (size_t n = i; n < dq.size(); n += 15) coord.push_back(dq[n]);
    const NoiseStats st = stats(coord);
    EXPECT_GE(st.min, -s) << "qpos[" << i << "]";
    EXPECT_LT(st.max, s) << "qpos[" << i << "]";
    EXPECT_NEAR(st.var, s * s / 3, 0.1 * s * s / 3) << "qpos[" << i << "]";
  }
  EXPECT_NEAR(stats(dv).var, s * s, 0.04 * s * s);
}

TEST(ResetNoise, ZeroScaleStartsExactlyAtQpos0) {
  for (const std::string& name : env_names()) {
    auto env = make(name, 0.0);
    env->reset(9);
    const mjModel* m = env->model();
    EXPECT_EQ(env->qpos(), std::vector<double>(m->qpos0, m->qpos0 + m->nq)) << name;
    EXPECT_EQ(env->qvel(), std::vector<double>(m->nv, 0.0)) << name;
  }
}

TEST(ResetNoise, ScaleComesFromConfig) {
  auto env = make("hopper", 0.05);
  EXPECT_EQ(env->reset_noise_scale(), 0.05);
  std::vector<double> dq, dv;
  reset_samples(*env, 500, dq, dv);
  EXPECT_GT(stats(dq).max, 0.04);
}

// ---- determinism -----------------------------------------------------------------------------

std::vector<double> trajectory(const std::string& name, uint64_t seed) {
  auto env = make(name);
  std::vector<double> out = env->reset(seed);
  const int act = env->spec().act_dim;
  for (int k = 0; k < 200; ++k) {
    std::vector<double> a(act);
    for (int i = 0; i < act; ++i) a[i] = 0.8 * std::sin(0.05 * k + i);
    StepResult r = env->step(a);
    out.insert(out.end(), r.obs.begin(), r.obs.end());
    out.push_back(r.reward);
    if (r.terminated || r.truncated) {
      const auto obs = env->reset();
      out.insert(out.end(), obs.begin(), obs.end());
    }
  }
  return out;
}

TEST(Determinism, SameSeedSameTrajectoryBitForBit) {
  for (const std::string& name : env_names()) {
    EXPECT_EQ(trajectory(name, 5), trajectory(name, 5)) << name;
    EXPECT_NE(trajectory(name, 5), trajectory(name, 6)) << name;
  }
}

TEST(Determinism, ResetWithSeedRestartsTheNoiseStream) {
  auto env = make("walker2d");
  const auto first = env->reset(11);
  const auto second = env->reset();
  EXPECT_NE(first, second);
  EXPECT_EQ(env->reset(11), first);
  EXPECT_EQ(env->reset(), second);
}

// ---- bad models and actions ------------------------------------------------------------------

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(BadInput, MissingModelFileIsNamed) {
  EnvConfig c;
  c.model = "/nonexistent/hopper.xml";
  try {
    Environment::make(c);
    FAIL() << "no error";
  } catch (const EnvError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("model file '/nonexistent/hopper.xml' does not exist or is not a regular "
                       "file"),
              std::string::npos)
        << msg;
  }
}

TEST(BadInput, InvalidModelCarriesMuJoCosMessage) {
  EnvConfig c;
  c.model = write_temp("broken.xml", "<mujoco><worldbody><body><geom type='nosuch'/></body>");
  try {
    Environment::make(c);
    FAIL() << "no error";
  } catch (const EnvError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cannot load model"), std::string::npos) << msg;
    EXPECT_NE(msg.find("MuJoCo says: "), std::string::npos) << msg;
    EXPECT_GT(msg.size(), msg.find("MuJoCo says: ") + 14) << "MuJoCo's own text follows";
  }
}

TEST(BadInput, ModelThatDoesNotFitTheEnvIsRefused) {
  EnvConfig c;
  c.name = "walker2d";
  c.model = "hopper.xml";
  EXPECT_THROW(
      {
        try {
          Environment::make(c);
        } catch (const EnvError& e) {
          EXPECT_STREQ(e.what(), ("model '" + default_models_dir() +
                                  "/hopper.xml' has nq=6 but walker2d needs nq=9")
                                     .c_str());
          throw;
        }
      },
      EnvError);
}

TEST(BadInput, WrongActionSizeAndNonFiniteActionsAreRefused) {
  auto env = make("hopper");
  env->reset(0);
  EXPECT_THROW(env->step({0, 0}), EnvError);
  EXPECT_THROW(env->step({0, kNaN, 0}), EnvError);
}

TEST(BadInput, UnknownEnvNameListsTheAllowedOnes) {
  EnvConfig c;
  c.name = "humanoid";
  try {
    Environment::make(c);
    FAIL();
  } catch (const EnvError& e) {
    EXPECT_STREQ(e.what(),
                 "unknown environment 'humanoid' (allowed: hopper, half_cheetah, walker2d, ant, "
                 "inverted_pendulum)");
  }
}

}  // namespace
}  // namespace td3sim::env

namespace td3sim::env {
namespace {

// A saved state restored into a fresh env continues bit for bit (checkpoints rely on it).
TEST(State, SaveAndRestoreContinueBitForBit) {
  for (const std::string& name : env_names()) {
    auto a = make(name);
    a->reset(21);
    const int act = a->spec().act_dim;
    auto action = [&](int k) {
      std::vector<double> u(act);
      for (int i = 0; i < act; ++i) u[i] = 0.7 * std::sin(0.3 * k + i);
      return u;
    };
    for (int k = 0; k < 37; ++k) {
      if (a->step(action(k)).terminated) a->reset();
    }
    const EnvState saved = a->save_state();
    auto b = make(name);
    b->reset(999);
    b->restore_state(saved);
    for (int k = 37; k < 80; ++k) {
      const StepResult ra = a->step(action(k)), rb = b->step(action(k));
      ASSERT_EQ(ra.obs, rb.obs) << name << " step " << k;
      ASSERT_EQ(ra.reward, rb.reward) << name << " step " << k;
      ASSERT_EQ(ra.terminated, rb.terminated);
      ASSERT_EQ(ra.truncated, rb.truncated);
      if (ra.terminated || ra.truncated) {
        ASSERT_EQ(a->reset(), b->reset()) << name;
      }
    }
  }
}

}  // namespace
}  // namespace td3sim::env
