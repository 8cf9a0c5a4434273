#include "experiments/dse_design.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "accelerator/engine.h"
#include "env_bridge/environment.h"
#include "io/csv.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

// What a quantity is read from: the design's config after sizing, the engine's report and the
// variant's learning results (none: unknown).
struct DesignFacts {
  const Config& config;
  const json& report;
  const LearningResults::Change* learning;

  double number(const json& j) const { return j.get<double>(); }
  double power(const char* key) const { return number(report["power"][key]); }
  double total(const char* resource) const {
    return number(report["resources"]["total"][resource]);
  }
  double share(const char* resource) const {
    return total(resource) / number(report["resources"]["capacity"][resource]);
  }
  double phase_us(const char* phase) const {  // cycles per iteration at the clock
    return report["cycles_per_iteration"]["by_phase"].value(phase, 0.0) /
           number(report["clock_mhz"]);
  }
};

const std::vector<DseQuantity>& dse_quantities() {
  using F = const DesignFacts&;
  static const std::vector<DseQuantity> q = {
      {"array_count", "", "systolic arrays (hw.array.count, after sizing)", false,
       [](F f) { return double(f.config.hw.array.count); }},
      {"array_rows", "", "PE rows of each array", false,
       [](F f) { return double(f.config.hw.array.shape.rows); }},
      {"array_cols", "", "PE columns of each array", false,
       [](F f) { return double(f.config.hw.array.shape.cols); }},
      {"pes", "", "processing elements in all arrays", false,
       [](F f) { return f.number(f.report["array"]["pe_count"]); }},
      {"clock_mhz", "MHz",
       "the clock the design runs at: the requested hw.clock_mhz, or the lower one it closes "
       "timing at (docs/accelerator.md, Timing closure)",
       false, [](F f) { return f.number(f.report["clock_mhz"]); }},
      {"requested_mhz", "MHz", "the requested kernel clock (hw.clock_mhz)", false,
       [](F f) { return f.number(f.report["clock"]["requested_mhz"]); }},
      {"fmax_mhz", "MHz", "the highest clock the routed design meets timing at", false,
       [](F f) { return f.number(f.report["clock"]["fmax_mhz"]); }},
      {"fips", "1/s", "full iterations per second over the timed iterations", false,
       [](F f) { return f.number(f.report["fips"]); }},
      {"iteration_us", "us", "one full iteration: 1e6 / fips", false,
       [](F f) { return 1e6 / f.number(f.report["fips"]); }},
      {"peak_fips", "1/s", "FIPS if every PE did a useful MAC every cycle", false,
       [](F f) { return f.number(f.report["array"]["peak_fips"]); }},
      {"share_of_peak", "", "fips / peak_fips", false,
       [](F f) { return f.number(f.report["array"]["share_of_peak"]); }},
      {"power_w", "W", "total power: static + dynamic", false,
       [](F f) { return f.power("total_w"); }},
      {"static_w", "W", "static power", false, [](F f) { return f.power("static_w"); }},
      {"dynamic_w", "W", "dynamic power, from the units' actions", false,
       [](F f) { return f.power("dynamic_w"); }},
      {"fips_per_w", "1/(s W)", "fips / power_w", false, [](F f) { return f.power("fips_per_w"); }},
      {"ff", "", "flip-flops", false, [](F f) { return f.total("ff"); }},
      {"lut", "", "LUTs", false, [](F f) { return f.total("lut"); }},
      {"bram36", "", "36 Kb block RAMs", false, [](F f) { return f.total("bram36"); }},
      {"uram", "", "288 Kb UltraRAMs", false, [](F f) { return f.total("uram"); }},
      {"dsp", "", "DSP slices", false, [](F f) { return f.total("dsp"); }},
      {"ff_util", "", "ff / the device's", false, [](F f) { return f.share("ff"); }},
      {"lut_util", "", "lut / the device's", false, [](F f) { return f.share("lut"); }},
      {"bram36_util", "", "bram36 / the device's", false, [](F f) { return f.share("bram36"); }},
      {"uram_util", "", "uram / the device's", false, [](F f) { return f.share("uram"); }},
      {"dsp_util", "", "dsp / the device's", false, [](F f) { return f.share("dsp"); }},
      {"fits", "",
       "1 when the design can be built on the device: every resource within it, and a clock "
       "Vitis can set (f_max at least hw.timing.minimum_mhz); else 0",
       false,
       [](F f) {
         return f.report["resources"]["fits"].get<bool>() && f.report["clock"]["builds"].get<bool>()
                    ? 1.0
                    : 0.0;
       }},
      {"forward_us", "us", "forward passes per iteration (phases overlap when overlapped)", false,
       [](F f) { return f.phase_us("forward"); }},
      {"backward_us", "us", "backward passes per iteration", false,
       [](F f) { return f.phase_us("backward"); }},
      {"weight_update_us", "us", "weight updates per iteration", false,
       [](F f) { return f.phase_us("weight_update"); }},
      {"target_sync_us", "us", "target-network updates per iteration", false,
       [](F f) { return f.phase_us("target_sync"); }},
      {"loss_us", "us", "the loss unit per iteration", false,
       [](F f) { return f.phase_us("loss"); }},
      {"sample_us", "us", "replay sampling per iteration", false,
       [](F f) { return f.phase_us("sample"); }},
      {"decision_us", "us", "the actor's decision per iteration", false,
       [](F f) { return f.phase_us("decision"); }},
      {"host_us", "us", "the host's MuJoCo step per iteration", false,
       [](F f) { return f.phase_us("host"); }},
      {"pcie_us", "us", "PCIe transfers per iteration", false,
       [](F f) { return f.phase_us("pcie"); }},
      {"learning_change_pct", "%",
       "the variant's learning performance against TD3-ori (committed results)", true,
       [](F f) { return f.learning ? f.learning->pct : NAN; }},
      {"learning_low_pct", "%", "the low end of that change's 95% interval", true,
       [](F f) { return f.learning ? f.learning->low : NAN; }},
      {"learning_high_pct", "%", "the high end of that change's 95% interval", true,
       [](F f) { return f.learning ? f.learning->high : NAN; }},
  };
  return q;
}

std::vector<std::string> dse_quantity_names(bool learning_only) {
  std::vector<std::string> names;
  for (const DseQuantity& q : dse_quantities()) {
    if (!learning_only || q.learning) names.push_back(q.name);
  }
  return names;
}

size_t dse_quantity(const std::string& name) {
  const std::vector<DseQuantity>& q = dse_quantities();
  for (size_t i = 0; i < q.size(); ++i) {
    if (name == q[i].name) return i;
  }
  throw std::out_of_range("no DSE quantity " + name);
}

// ---- the space --------------------------------------------------------------------------------

DesignSpace::DesignSpace(const std::vector<DseParameter>& parameters) : parameters_(parameters) {
  for (const DseParameter& p : parameters_) {
    std::map<std::string, uint32_t> index;
    for (size_t i = 0; i < p.labels.size(); ++i) index[p.labels[i]] = static_cast<uint32_t>(i);
    label_index_.push_back(std::move(index));
    const uint64_t n = p.labels.size();
    size_ = size_ > kHuge / n ? kHuge : size_ * n;
  }
}

Design DesignSpace::at(uint64_t index) const {
  Design d(parameters_.size());
  for (size_t p = parameters_.size(); p-- > 0;) {
    const uint64_t n = parameters_[p].labels.size();
    d[p] = static_cast<uint32_t>(index % n);
    index /= n;
  }
  return d;
}

uint64_t DesignSpace::index(const Design& d) const {
  uint64_t index = 0;
  for (size_t p = 0; p < parameters_.size(); ++p) {
    index = index * parameters_[p].labels.size() + d[p];
  }
  return index;
}

std::vector<std::string> DesignSpace::labels(const Design& d) const {
  std::vector<std::string> out;
  for (size_t p = 0; p < parameters_.size(); ++p) out.push_back(parameters_[p].labels[d[p]]);
  return out;
}

std::optional<Design> DesignSpace::find(const std::vector<std::string>& labels) const {
  if (labels.size() != parameters_.size()) return std::nullopt;
  Design d;
  for (size_t p = 0; p < labels.size(); ++p) {
    const auto it = label_index_[p].find(labels[p]);
    if (it == label_index_[p].end()) return std::nullopt;
    d.push_back(it->second);
  }
  return d;
}

// ---- learning results -------------------------------------------------------------------------

LearningResults::LearningResults(const std::string& folder) : folder_(folder) {
  std::error_code ec;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 10 && name.compare(name.size() - 10, 10, "_stats.csv") == 0) {
      files.push_back(e.path());
    }
  }
  if (ec || files.empty()) {
    throw ConfigError("learning: " + folder +
                      (ec ? ": " + ec.message() : std::string(": no *_stats.csv in it")) +
                      " (allowed: a folder of `td3sim report` statistics, e.g. "
                      "docs/results/b100k)");
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    const auto header = parse_csv_line(line);
    auto column = [&](const char* name) -> size_t {
      const auto it = header ? std::find(header->begin(), header->end(), name) : header->end();
      if (!header || it == header->end()) {
        throw ConfigError(file.string() + ": no column " + name +
                          " (allowed: the statistics `td3sim report` writes)");
      }
      return static_cast<size_t>(it - header->begin());
    };
    const size_t env = column("env"), variant = column("variant"), pct = column("change_pct"),
                 low = column("change_ci_low"), high = column("change_ci_high");
    for (int row = 2; std::getline(in, line); ++row) {
      auto f = parse_csv_line(line);
      if (f && f->size() < header->size()) f->resize(header->size());  // empty fields left off
      if (!f || f->size() != header->size()) {
        throw ConfigError(file.string() + ":" + std::to_string(row) + ": not a row of " +
                          std::to_string(header->size()) + " fields");
      }
      const std::string& v = (*f)[variant];
      Change c{0, 0, 0};  // TD3-ori, the reference, has no change of its own
      if (v != "td3_ori") {
        try {
          c = {std::stod((*f)[pct]), std::stod((*f)[low]), std::stod((*f)[high])};
        } catch (const std::exception&) {
          throw ConfigError(file.string() + ":" + std::to_string(row) + ": " + v +
                            ": change_pct, change_ci_low, change_ci_high are not numbers");
        }
      }
      changes_.emplace(std::make_pair((*f)[env], v), c);  // the first file's row wins
    }
  }
}

const LearningResults::Change* LearningResults::find(const std::string& env,
                                                     const std::string& variant) const {
  const auto it = changes_.find({env, variant});
  if (it != changes_.end()) return &it->second;
  // TD3-ori is the reference of every robot with results, the average's too.
  static const Change reference{0, 0, 0};
  if (variant == "td3_ori" && !variants(env).empty()) return &reference;
  return nullptr;
}

std::vector<std::string> LearningResults::variants(const std::string& env) const {
  std::vector<std::string> out;
  for (const auto& [key, change] : changes_) {
    if (key.first == env) out.push_back(key.second);
  }
  return out;
}

std::string learning_env(const DseSpec& spec) {
  return spec.learning_env.empty() ? spec.env : spec.learning_env;
}

// ---- one design -------------------------------------------------------------------------------

Evaluator::Evaluator(const DseSpec& spec, const LearningResults& learning)
    : spec_(spec), learning_(learning), space_(spec.parameters) {}

Evaluator::Load Evaluator::load_of(const Design& design) const {
  Load l{spec_.variant, spec_.hw, spec_.set, false};
  for (const Override& o : spec_.set) l.td3_changed |= o.key_path.rfind("td3.", 0) == 0;
  for (size_t p = 0; p < design.size(); ++p) {
    const DseParameter& parameter = spec_.parameters[p];
    for (const auto& [key, value] : parameter.settings[design[p]]) {
      if (key == "variant") {
        l.variant = value;
      } else if (key == "hw") {
        l.hw = value;
      } else {
        l.overrides.push_back(
            {key, value,
             "parameter " + parameter.name + " = " + parameter.labels[design[p]] + ": " + key});
        l.td3_changed |= key.rfind("td3.", 0) == 0;
      }
    }
  }
  return l;
}

Config Evaluator::config(const Design& design) {
  const Load l = load_of(design);
  auto composed = composed_.find({l.variant, l.hw});
  if (composed == composed_.end()) {
    const std::string run_config = default_config_path();
    Includes includes = dse_includes(l.variant, l.hw, "dse " + spec_.name);
    includes.env = find_env_config(run_config, spec_.env, "dse " + spec_.name + ": env");
    composed =
        composed_.emplace(std::make_pair(l.variant, l.hw), ComposedConfig(run_config, includes))
            .first;
  }
  return composed->second.load(l.overrides);
}

DesignResult Evaluator::evaluate(const Design& design) {
  Config c;
  try {
    c = config(design);
  } catch (const ConfigError& e) {
    DesignResult refused;
    refused.error = e.what();  // a combination the config's rules refuse
    return refused;
  }
  // A bad environment model fails as in `estimate` (the timing needs only its dimensions); MuJoCo
  // loads one model at a time.
  if (environments_.insert(c.env.name + "\n" + c.env.model).second) {
    static std::mutex loading;
    const std::lock_guard<std::mutex> lock(loading);
    env::Environment::make(c.env);
  }
  return result(
      design, c,
      timing_estimate(c, c.td3.batch_size, spec_.iterations, Accelerator::Gemms::left_out));
}

DesignResult Evaluator::result(const Design& design, const Config& c, const json& r) const {
  const Load l = load_of(design);
  const LearningResults::Change* change =
      l.td3_changed ? nullptr : learning_.find(learning_env(spec_), l.variant);
  const DesignFacts facts{c, r, change};
  DesignResult out;
  for (const DseQuantity& q : dse_quantities()) out.values.push_back(q.value(facts));
  out.valid = true;
  return out;
}

}  // namespace td3sim
