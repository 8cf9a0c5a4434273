// The learning tables' statistics (experiments/statistics.h) against closed forms: the bootstrap
// interval of a mean beside the t interval, changes of well-separated and overlapping arms,
// verdicts.
#include "experiments/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "numerics/random.h"

namespace td3sim::stats {
namespace {

std::vector<double> normal_sample(size_t n, double mu, double sigma, uint64_t seed) {
  numerics::Rng rng(seed);
  std::vector<double> x(n);
  for (double& v : x) v = mu + sigma * rng.normal();
  return x;
}

double sample_sd(const std::vector<double>& x) {
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

TEST(Statistics, BootstrapIntervalOfAMeanMatchesTheNormalTheory) {
  // n = 10 normal values: the percentile bootstrap's interval is about the normal interval of
  // the plug-in spread, mean ± 1.96·s·sqrt((n−1)/n)/sqrt(n), a little narrower than the t
  // interval (2.262 instead of 1.96). Averaged over 200 samples, to steady the comparison.
  double ratio = 0;
  int covered = 0;
  for (uint64_t k = 0; k < 200; ++k) {
    const std::vector<double> x = normal_sample(10, 5.0, 2.0, 100 + k);
    const Interval i = bootstrap_mean(x, k, 2000);
    ASSERT_TRUE(i.known());
    EXPECT_LE(i.low, mean(x));
    EXPECT_GE(i.high, mean(x));
    const double normal = 2 * 1.96 * sample_sd(x) * std::sqrt(0.9) / std::sqrt(10.0);
    ratio += (i.high - i.low) / normal / 200;
    covered += i.contains(5.0);
  }
  EXPECT_NEAR(ratio, 1.0, 0.06);
  // The percentile bootstrap under-covers at n = 10 (about 91% for a nominal 95%).
  EXPECT_GE(covered, 170);
  EXPECT_LE(covered, 196);
}

TEST(Statistics, BootstrapIsDeterministicAndExactOnSmallCases) {
  const std::vector<double> x = normal_sample(10, 0, 1, 9);
  const Interval a = bootstrap_mean(x, 42, 500), b = bootstrap_mean(x, 42, 500),
                 c = bootstrap_mean(x, 43, 500);
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  EXPECT_TRUE(a.low != c.low || a.high != c.high) << "the seed draws the resamples";
  const Interval constant = bootstrap_mean({2.5, 2.5, 2.5, 2.5, 2.5}, 1);
  EXPECT_EQ(constant.low, 2.5);
  EXPECT_EQ(constant.high, 2.5);
  // {0, 0, 0, 0, 10}: a resample's mean is 2 per draw of the 10. No 10 at all has probability
  // 0.8^5 = 33% (> 2.5%), so the low end is 0; three or more 10s have 5.8% and four or more 0.67%,
  // so the 97.5th percentile is 6.
  const Interval skewed = bootstrap_mean({0.0, 0.0, 0.0, 0.0, 10.0}, 7);
  EXPECT_EQ(skewed.low, 0.0);
  EXPECT_EQ(skewed.high, 6.0);
  static_assert(kMinSeeds == 5);
  EXPECT_FALSE(bootstrap_mean({1.0, 2.0, 3.0, 4.0}, 1).known())
      << "four seeds: a percentile interval would cover about 81%, not 95%";
  EXPECT_FALSE(bootstrap_mean({120.0, 130.0}, 7).known());
  EXPECT_FALSE(bootstrap_mean({1.0}, 1).known()) << "one seed has no interval";
  EXPECT_FALSE(bootstrap_mean({}, 1).known());
}

TEST(Statistics, ChangeIntervalsAndVerdicts) {
  EXPECT_DOUBLE_EQ(change_pct(80, 100), -20.0);
  EXPECT_DOUBLE_EQ(change_pct(-80, -100), 20.0) << "against |base|";
  EXPECT_TRUE(std::isnan(change_pct(1, 0)));

  // Well separated: 50 ± 2 against 100 ± 2 over 10 seeds is −50% within a few %.
  const Arms separated{normal_sample(10, 50, 2, 1), normal_sample(10, 100, 2, 2)};
  const Interval down = bootstrap_change({separated}, 3);
  EXPECT_GT(down.low, -56);
  EXPECT_LT(down.high, -44);
  EXPECT_TRUE(down.contains(change_pct(mean(separated.variant), mean(separated.base))));
  EXPECT_EQ(verdict(down, -20), Verdict::kAgrees);
  EXPECT_EQ(verdict(down, +5), Verdict::kContradicts);
  EXPECT_EQ(verdict(down, NAN), Verdict::kInconclusive);

  // Overlapping: 95 ± 30 against 100 ± 30: the interval holds zero.
  const Arms overlapping{normal_sample(10, 95, 30, 4), normal_sample(10, 100, 30, 5)};
  const Interval unsure = bootstrap_change({overlapping}, 6);
  EXPECT_LT(unsure.low, 0);
  EXPECT_GT(unsure.high, 0);
  EXPECT_EQ(verdict(unsure, -20), Verdict::kInconclusive);

  // Over two robots: the average of −50% and about −5%.
  const Interval average = bootstrap_change({separated, overlapping}, 7);
  const double expected = (change_pct(mean(separated.variant), mean(separated.base)) +
                           change_pct(mean(overlapping.variant), mean(overlapping.base))) /
                          2;
  EXPECT_TRUE(average.contains(expected)) << average.low << " " << average.high;
  EXPECT_GT(average.high - average.low, down.high - down.low) << "carries the wider robot";

  // An arm with fewer than kMinSeeds seeds has no interval, and no verdict, however far apart
  // the arms lie: 2 seeds at 50 against 10 at 100.
  const Arms few{{50.0, 50.5}, normal_sample(10, 100, 2, 8)};
  EXPECT_FALSE(bootstrap_change({few}, 1).known());
  EXPECT_EQ(verdict(bootstrap_change({few}, 1), -20), Verdict::kInconclusive);
  EXPECT_FALSE(bootstrap_change({separated, few}, 1).known()) << "every robot needs both arms";
}

TEST(Statistics, PairedChangeDrawsEachSeedForBothArms) {
  // A variant at exactly 0.8 of TD3-ori on every seed: each paired resample's change is −20%,
  // whatever seeds it draws, while the unpaired interval carries both arms' spread.
  const std::vector<double> base = normal_sample(10, 100, 30, 11);
  std::vector<double> scaled;
  for (double v : base) scaled.push_back(0.8 * v);
  const Arms proportional{scaled, base};
  const Interval paired = bootstrap_change_paired({proportional}, 12);
  ASSERT_TRUE(paired.known());
  EXPECT_NEAR(paired.low, -20.0, 1e-9);
  EXPECT_NEAR(paired.high, -20.0, 1e-9);
  const Interval unpaired = bootstrap_change({proportional}, 12);
  EXPECT_GT(unpaired.high - unpaired.low, 20.0) << unpaired.low << " " << unpaired.high;
  EXPECT_TRUE(unpaired.contains(-20.0));

  // Independent arms: pairing has nothing to use, and the paired interval is about as wide as
  // the unpaired one (the same variance of the difference of means), over 100 samples.
  double ratio = 0;
  for (uint64_t k = 0; k < 100; ++k) {
    const Arms independent{normal_sample(10, 90, 20, 200 + k), normal_sample(10, 100, 20, 400 + k)};
    const Interval p = bootstrap_change_paired({independent}, k, 2000);
    const Interval u = bootstrap_change({independent}, k, 2000);
    ratio += (p.high - p.low) / (u.high - u.low) / 100;
  }
  EXPECT_NEAR(ratio, 1.0, 0.08);

  // Correlated arms (a seed's two runs share most of their spread): narrower than unpaired.
  std::vector<double> near;
  const std::vector<double> noise = normal_sample(10, 0, 3, 13);
  for (size_t i = 0; i < base.size(); ++i) near.push_back(0.9 * base[i] + noise[i]);
  const Arms correlated{near, base};
  const Interval p = bootstrap_change_paired({correlated}, 14),
                 u = bootstrap_change({correlated}, 14);
  EXPECT_LT(p.high - p.low, 0.5 * (u.high - u.low));
  EXPECT_TRUE(p.contains(change_pct(mean(near), mean(base))));

  // Pairs need arms of one size, at least kMinSeeds, on every robot.
  EXPECT_FALSE(bootstrap_change_paired({Arms{normal_sample(9, 90, 20, 1), base}}, 1).known());
  EXPECT_FALSE(bootstrap_change_paired({Arms{{1, 2, 3, 4}, {1, 2, 3, 4}}}, 1).known());
  EXPECT_FALSE(bootstrap_change_paired({}, 1).known());
  EXPECT_FALSE(
      bootstrap_change_paired({proportional, Arms{{1, 2, 3, 4}, {1, 2, 3, 4}}}, 1).known());
  // Deterministic: the same arms and seed give the same interval.
  const Interval again = bootstrap_change_paired({correlated}, 14);
  EXPECT_EQ(again.low, p.low);
  EXPECT_EQ(again.high, p.high);
}

}  // namespace
}  // namespace td3sim::stats
