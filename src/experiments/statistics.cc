#include "experiments/statistics.h"

#include <algorithm>
#include <cmath>

#include "io/files.h"
#include "numerics/random.h"

namespace td3sim::stats {

namespace {

// One resample of `x`'s mean: x.size() draws with replacement.
double resampled_mean(const std::vector<double>& x, numerics::Rng& rng) {
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sum += x[static_cast<size_t>(rng.uniform() * static_cast<double>(x.size()))];
  }
  return sum / static_cast<double>(x.size());
}

// The 2.5th and 97.5th percentiles of `v` (sorted here): the order statistics at 2.5% and 97.5%
// of the resamples.
Interval percentiles(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  const auto at = [&](double q) {
    return v[std::min(n - 1, static_cast<size_t>(std::floor(q * static_cast<double>(n))))];
  };
  return {at(0.025), at(0.975)};
}

constexpr Interval kUnknown{NAN, NAN};

// The 95% percentile interval of `resamples` resamples of the change averaged over the robots of
// `arms`, one robot's resampled change drawn by `resampled_change(arm, rng)`; unknown without
// robots, or when a resample's baseline mean is 0.
template <class ResampledChange>
Interval average_change_interval(const std::vector<Arms>& arms, uint64_t seed, int resamples,
                                 const ResampledChange& resampled_change) {
  if (arms.empty()) return kUnknown;
  numerics::Rng rng(seed);
  std::vector<double> changes(static_cast<size_t>(resamples));
  for (double& c : changes) {
    double sum = 0;
    for (const Arms& a : arms) sum += resampled_change(a, rng);
    c = sum / static_cast<double>(arms.size());
  }
  if (std::any_of(changes.begin(), changes.end(), [](double c) { return std::isnan(c); })) {
    return kUnknown;
  }
  return percentiles(std::move(changes));
}

}  // namespace

bool Interval::known() const {
  return std::isfinite(low) && std::isfinite(high);
}

bool Interval::contains(double v) const {
  return known() && low <= v && v <= high;
}

double mean(const std::vector<double>& x) {
  if (x.empty()) return NAN;
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double change_pct(double v, double base) {
  if (!std::isfinite(v) || !std::isfinite(base) || base == 0) return NAN;
  return 100.0 * (v - base) / std::abs(base);
}

Interval bootstrap_mean(const std::vector<double>& x, uint64_t seed, int resamples) {
  if (x.size() < kMinSeeds) return kUnknown;
  numerics::Rng rng(seed);
  std::vector<double> means(static_cast<size_t>(resamples));
  for (double& m : means) m = resampled_mean(x, rng);
  return percentiles(std::move(means));
}

Interval bootstrap_change(const std::vector<Arms>& arms, uint64_t seed, int resamples) {
  for (const Arms& a : arms) {
    if (a.variant.size() < kMinSeeds || a.base.size() < kMinSeeds) return kUnknown;
  }
  return average_change_interval(arms, seed, resamples, [](const Arms& a, numerics::Rng& rng) {
    const double v = resampled_mean(a.variant, rng);
    return change_pct(v, resampled_mean(a.base, rng));
  });
}

Interval bootstrap_change_paired(const std::vector<Arms>& arms, uint64_t seed, int resamples) {
  for (const Arms& a : arms) {
    if (a.variant.size() != a.base.size() || a.base.size() < kMinSeeds) return kUnknown;
  }
  return average_change_interval(arms, seed, resamples, [](const Arms& a, numerics::Rng& rng) {
    const size_t n = a.base.size();
    double variant = 0, base = 0;
    for (size_t i = 0; i < n; ++i) {
      const auto k = static_cast<size_t>(rng.uniform() * static_cast<double>(n));
      variant += a.variant[k];
      base += a.base[k];
    }
    return change_pct(variant / static_cast<double>(n), base / static_cast<double>(n));
  });
}

Verdict verdict(const Interval& change, double paper) {
  if (!change.known() || !std::isfinite(paper) || paper == 0) return Verdict::kInconclusive;
  const bool below = change.high<0, above = change.low> 0;
  if (!below && !above) return Verdict::kInconclusive;
  return (below == (paper < 0)) ? Verdict::kAgrees : Verdict::kContradicts;
}

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kAgrees:
      return "agrees";
    case Verdict::kContradicts:
      return "contradicts";
    case Verdict::kInconclusive:
      return "inconclusive";
  }
  return "?";
}

uint64_t seed_of(const std::string& name) {
  return fnv1a64(name);
}

}  // namespace td3sim::stats
