#pragma once
// The statistics of the learning tables (td3sim report): 95% confidence intervals over seeds by
// the percentile bootstrap, the change of a variant against TD3-ori with its interval, and the
// verdict of such an interval against the paper's change. Seeded and deterministic: the same
// values and seed give the same interval, on every machine.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace td3sim::stats {

constexpr int kResamples = 10000;

// The fewest seeds in an arm that get an interval. The percentile bootstrap of a mean of n
// values is about mean ± 1.96·s·sqrt((n−1)/n)/sqrt(n), so for normal values it covers the true
// mean with probability P(|t(n−1)| ≤ 1.96·sqrt((n−1)/n)): 60% at n = 2, 75% at 3, 81% at 4,
// 85% at 5, 90% at 10, for a nominal 95%. Below 5 an interval would claim far more than it
// holds, so the cell shows its mean alone and its verdict is inconclusive.
constexpr size_t kMinSeeds = 5;

struct Interval {
  double low, high;  // NaN when an arm has fewer than kMinSeeds values
  bool known() const;
  bool contains(double v) const;
};

double mean(const std::vector<double>& x);

// 100 (v - base) / |base|: the paper's "change against TD3-ori" in percent.
double change_pct(double v, double base);

// The 95% percentile-bootstrap interval of the mean of `x`: `resamples` resamples of x with
// replacement drawn from numerics::Rng(seed), and their 2.5th and 97.5th percentiles.
Interval bootstrap_mean(const std::vector<double>& x, uint64_t seed, int resamples = kResamples);

// One robot's two arms: a variant's values over seeds and TD3-ori's.
struct Arms {
  std::vector<double> variant, base;
};

// The 95% interval of the change of the mean, change_pct(mean(variant), mean(base)), averaged
// over the robots of `arms` (one robot: its change). Each resample draws every arm of every robot
// independently with replacement (unpaired: nothing is assumed of how a variant's seeds relate to
// TD3-ori's), so the interval of the average carries every robot's spread.
Interval bootstrap_change(const std::vector<Arms>& arms, uint64_t seed, int resamples = kResamples);

// The same interval with the seeds paired: variant[i] and base[i] of a robot are one seed's two
// runs (in a sweep they share their random start transitions, and their initial weights where
// the networks have the same shapes), and each resample draws a robot's seed indices once, for
// both arms. Where the arms move together over seeds the interval is narrower than the unpaired
// one; where they do not, about as wide. Unknown unless every robot's arms have the same size,
// at least kMinSeeds.
Interval bootstrap_change_paired(const std::vector<Arms>& arms, uint64_t seed,
                                 int resamples = kResamples);

// Whether an interval of a measured change supports the paper's change `paper`: it lies wholly on
// the paper's side of zero (agrees), wholly on the other side (contradicts), or holds zero or is
// unknown (inconclusive at this budget).
enum class Verdict { kAgrees, kContradicts, kInconclusive };
Verdict verdict(const Interval& change, double paper);
const char* to_string(Verdict v);

// A seed for a cell's resamples from its name, so that a cell's interval does not depend on
// which other cells a report holds.
uint64_t seed_of(const std::string& name);

}  // namespace td3sim::stats
