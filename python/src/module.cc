// td3sim's Python module, `td3sim._native` (docs/python.md): the config reader, the in-process
// estimate (the plain engine), the DSE, the array's cycle model and the BFP arithmetic, each the
// same C++ the command line runs. The package td3sim (python/td3sim/) wraps these in Python's
// terms: dicts, NumPy arrays and PyTorch tensors, warnings, DataFrames.
//
// Long calls release the GIL. On the main thread they also take SIGINT for their duration (as
// the command line does): a Ctrl-C stops the work where the command line would stop it, and the
// call raises KeyboardInterrupt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pythread.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "accelerator/accelerator.h"
#include "cli/options.h"
#include "config/dse_spec.h"
#include "env_bridge/environment.h"
#include "experiments/dse.h"
#include "experiments/dse_design.h"
#include "io/files.h"
#include "modules/systolic_array_core.h"
#include "numerics/bfp.h"
#include "numerics/gemm.h"
#include "numerics/random.h"
#include "run/estimate.h"

namespace py = pybind11;

namespace td3sim::python {
namespace {

// ---- Ctrl-C ---------------------------------------------------------------------------------

std::atomic<bool> g_stop{false};
unsigned long g_main_thread = 0;  // the interpreter's main thread, which gets signals

// For the duration of a long call on the main thread: SIGINT and SIGTERM set g_stop instead of
// Python's handlers (which cannot run while C++ holds the thread), and Python's come back after.
class StopOnSignal {
 public:
  StopOnSignal() : active_(PyThread_get_thread_ident() == g_main_thread) {
    g_stop = false;
    if (!active_) return;
    struct sigaction sa {};
    sa.sa_handler = [](int) { g_stop = true; };
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopOnSignal() {
    if (!active_) return;
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

  // Raises KeyboardInterrupt in Python (call with the GIL held).
  [[noreturn]] static void interrupt() {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }

 private:
  bool active_;
  struct sigaction old_int_ {
  }, old_term_{};
};

// ---- configs --------------------------------------------------------------------------------

// What names a config in Python: the run config, the --env/--variant/--hw names, and KEY=VALUE
// overrides in order. Messages name the arguments as Python passes them.
cli::ConfigOptions config_options(const std::optional<std::string>& config, const std::string& env,
                                  const std::string& variant, const std::string& hw,
                                  const std::vector<std::string>& sets) {
  cli::ConfigOptions o;
  if (config) o.config_path = *config;
  o.config_option = "config";
  o.env_option = "env";
  o.variant_option = "variant";
  o.hw_option = "hw";
  o.set_option = "set";
  o.env = env;
  o.variant = variant;
  o.hw = hw;
  o.sets = sets;
  return o;
}

// The effective config as JSON text, key for key what `td3sim config` prints.
std::string config_json(const std::optional<std::string>& config, const std::string& env,
                        const std::string& variant, const std::string& hw,
                        const std::vector<std::string>& sets) {
  const Config c = config_options(config, env, variant, hw, sets).load();
  return to_json(c).dump();
}

// ---- estimate -------------------------------------------------------------------------------

EstimateOptions estimate_options(int64_t iterations, int64_t fill, bool timing_only) {
  if (iterations < 1) {
    throw ConfigError("iterations " + std::to_string(iterations) +
                      ": out of range (allowed: 1 or more)");
  }
  EstimateOptions e;
  e.iterations = iterations;
  e.fill = fill;
  e.timing_only = timing_only;
  e.engine = "plain";  // SystemC elaborates once per process; td3sim.estimate runs it in a child
  return e;
}

// `td3sim estimate --engine plain --json` in process (fill < 0: one batch).
std::string estimate_json(const std::optional<std::string>& config, const std::string& env,
                          const std::string& variant, const std::string& hw,
                          const std::vector<std::string>& sets, int64_t iterations, int64_t fill,
                          bool timing_only) {
  const Config c = config_options(config, env, variant, hw, sets).load();
  EstimateOptions e = estimate_options(iterations, fill, timing_only);
  if (e.fill < 0) e.fill = c.td3.batch_size;
  if (!timing_only) env::Environment::make(c.env);  // a bad model fails before anything runs
  nlohmann::json r;
  bool stopped = false;
  {
    StopOnSignal on_signal;
    e.stop = &g_stop;
    py::gil_scoped_release release;
    try {
      r = estimate(c, e);
    } catch (const EstimateStopped&) {
      stopped = true;
    }
  }
  if (stopped) StopOnSignal::interrupt();
  return r.dump();
}

// The C++ side of an estimate alone, for bench/python_bench.py: seconds per call of
// estimate_json's work (load the config, estimate, write the JSON) over `repeats` calls.
double time_estimate(const std::optional<std::string>& config, const std::string& env,
                     const std::string& variant, const std::string& hw,
                     const std::vector<std::string>& sets, int64_t iterations, int64_t fill,
                     bool timing_only, int repeats) {
  const cli::ConfigOptions o = config_options(config, env, variant, hw, sets);
  py::gil_scoped_release release;
  const auto start = std::chrono::steady_clock::now();
  size_t bytes = 0;
  for (int i = 0; i < repeats; ++i) {
    const Config c = o.load();
    EstimateOptions e = estimate_options(iterations, fill, timing_only);
    if (e.fill < 0) e.fill = c.td3.batch_size;
    bytes += estimate(c, e).dump().size();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return bytes > 0 ? seconds / repeats : 0.0;
}

// ---- DSE ------------------------------------------------------------------------------------

py::dict run_dse_from(const std::string& file, const std::string& env, const std::string& out,
                      const std::vector<std::string>& sets, int jobs, bool fresh,
                      const std::string& binary) {
  DseCommandLine line{env, out, {}};
  for (const std::string& s : sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("set " + printable(s) +
                        ": expected KEY=VALUE (for example hw.clock_mhz=200)");
    }
    line.set.push_back({s.substr(0, eq), s.substr(eq + 1), "set " + printable(s)});
  }
  if (!env.empty()) find_env_config(default_config_path(), env, "env");
  if (jobs < 1)
    throw ConfigError("jobs " + std::to_string(jobs) + ": out of range (allowed: 1 or more)");
  const DseSpec spec = load_dse_spec(file, line, dse_quantity_names(), dse_quantity_names(true));
  DseOptions options;
  options.jobs = jobs;
  options.fresh = fresh;
  options.binary = binary;
  DseResult r;
  {
    StopOnSignal on_signal;
    options.stop = &g_stop;
    py::gil_scoped_release release;
    r = run_dse(spec, options);
  }
  py::dict d;
  d["name"] = spec.name;
  d["dir"] = r.dir;
  d["written"] = r.written;
  d["looked_at"] = r.looked_at;
  d["timed"] = r.timed;
  d["feasible"] = r.feasible;
  d["pareto"] = r.pareto;
  d["seconds"] = r.seconds;
  d["stopped"] = r.stopped;
  d["unmet"] = r.unmet;
  d["recheck_differs"] = r.recheck_differs;
  d["hypervolume"] = r.hypervolume;
  return d;
}

// ---- the array's cycle model ----------------------------------------------------------------

modules::Split split_of(const std::string& split) {
  if (split == "batch") return modules::Split::batch;
  if (split == "output") return modules::Split::output;
  if (split == "tiles") return modules::Split::tiles;
  throw ConfigError("split '" + printable(split) +
                    "': not a known value (allowed: batch, output, tiles)");
}

modules::ArrayConfig array_of(int rows, int cols, int count, const std::string& split,
                              bool double_buffer, bool pipelined_folds, int add_latency,
                              int mul_latency) {
  auto check = [](const char* name, int64_t v, int64_t lo, int64_t hi) {
    if (v < lo || v > hi) {
      throw ConfigError(std::string(name) + " " + std::to_string(v) + ": out of range (allowed: " +
                        std::to_string(lo) + " to " + std::to_string(hi) + ")");
    }
  };
  check("rows", rows, 1, 4096);
  check("cols", cols, 1, 4096);
  check("count", count, 1, 65536);
  check("add_latency", add_latency, 1, 64);
  check("mul_latency", mul_latency, 0, 64);
  if (pipelined_folds && !double_buffer) {
    throw ConfigError(
        "pipelined_folds: needs double_buffer (the next tile waits in the shadow registers)");
  }
  modules::ArrayConfig a;
  a.shape = {rows, cols, double_buffer, pipelined_folds};
  a.shape.add_latency = add_latency;
  a.shape.mul_latency = mul_latency;
  a.count = count;
  a.split = split_of(split);
  return a;
}

uint64_t gemm_cycles(int rows, int cols, int64_t m, int64_t k, int64_t n, int count,
                     const std::string& split, bool double_buffer, bool pipelined_folds,
                     int add_latency, int mul_latency) {
  for (auto [name, v] : {std::pair{"m", m}, {"k", k}, {"n", n}}) {
    if (v < 1)
      throw ConfigError(std::string(name) + " " + std::to_string(v) +
                        ": out of range (allowed: 1 or more)");
  }
  const modules::ArrayConfig a =
      array_of(rows, cols, count, split, double_buffer, pipelined_folds, add_latency, mul_latency);
  return modules::gemm_cycles(a, m, k, n);
}

// The clocked PE model on integer operands: (cycles, exact sums).
py::tuple pe_level_gemm(int rows, int cols, bool double_buffer, bool pipelined_folds,
                        int add_latency, int mul_latency,
                        const py::array_t<int32_t, py::array::c_style | py::array::forcecast>& a,
                        const py::array_t<int32_t, py::array::c_style | py::array::forcecast>& b) {
  if (a.ndim() != 2 || b.ndim() != 2 || a.shape(1) != b.shape(0)) {
    throw ConfigError("pe_level_gemm: a (M x K) and b (K x N) must be 2-D with matching K");
  }
  const modules::ArrayConfig config =
      array_of(rows, cols, 1, "batch", double_buffer, pipelined_folds, add_latency, mul_latency);
  const numerics::IntMatrix A =
      Eigen::Map<const numerics::IntMatrix>(a.data(), a.shape(0), a.shape(1));
  const numerics::IntMatrix B =
      Eigen::Map<const numerics::IntMatrix>(b.data(), b.shape(0), b.shape(1));
  modules::PeLevelResult r;
  {
    py::gil_scoped_release release;
    r = modules::pe_level_gemm(config.shape, A, B);
  }
  py::array_t<int64_t> sums({r.sums.rows(), r.sums.cols()});
  std::memcpy(sums.mutable_data(), r.sums.data(), sizeof(int64_t) * r.sums.size());
  return py::make_tuple(r.cycles, sums);
}

// ---- BFP ------------------------------------------------------------------------------------

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

template <class E>
E enum_of(const std::string& what, const std::string& text,
          const std::vector<std::pair<std::string, E>>& names) {
  std::string allowed;
  for (const auto& [name, value] : names) {
    if (name == text) return value;
    allowed += (allowed.empty() ? "" : ", ") + name;
  }
  throw ConfigError(what + " '" + printable(text) + "': not a known value (allowed: " + allowed +
                    ")");
}

// A number format from Python's keywords (the YAML keys of td3.numerics, docs/numerics.md).
numerics::NumberFormat format_of(const std::string& kind, int mantissa_bits, int exponent_bits,
                                 const std::string& rounding, const std::string& block, int tile) {
  numerics::NumberFormat f;
  f.kind = enum_of<numerics::Kind>("kind", kind,
                                   {{"fp32", numerics::Kind::fp32}, {"bfp", numerics::Kind::bfp}});
  f.mantissa_bits = mantissa_bits;
  f.exponent_bits = exponent_bits;
  f.rounding = enum_of<numerics::Rounding>("rounding", rounding,
                                           {{"nearest_even", numerics::Rounding::nearest_even},
                                            {"truncate", numerics::Rounding::truncate},
                                            {"stochastic", numerics::Rounding::stochastic}});
  f.block = enum_of<numerics::BlockShape>("block", block,
                                          {{"whole", numerics::BlockShape::whole},
                                           {"row", numerics::BlockShape::row},
                                           {"column", numerics::BlockShape::column},
                                           {"tile", numerics::BlockShape::tile}});
  f.tile = tile;
  numerics::validate(f, "format");
  return f;
}

numerics::Operand operand_of(const std::string& operand) {
  return enum_of<numerics::Operand>(
      "operand", operand, {{"left", numerics::Operand::left}, {"right", numerics::Operand::right}});
}

// The matrix a 2-D array is (1-D: one row), read in place.
Eigen::Map<const numerics::Matrix> matrix_of(const FloatArray& x, const char* name) {
  if (x.ndim() == 1) return {x.data(), 1, x.shape(0)};
  if (x.ndim() == 2) return {x.data(), x.shape(0), x.shape(1)};
  throw ConfigError(std::string(name) + ": a " + std::to_string(x.ndim()) +
                    "-D array (allowed: 1-D, one row; or 2-D)");
}

// `m` as a NumPy array of `shape` that owns its storage: no copy.
FloatArray owning_array(numerics::Matrix&& m, std::vector<py::ssize_t> shape) {
  auto* owned = new numerics::Matrix(std::move(m));
  py::capsule free(owned, [](void* p) { delete static_cast<numerics::Matrix*>(p); });
  return FloatArray(std::move(shape), owned->data(), free);
}

std::vector<py::ssize_t> shape_of(const FloatArray& x) {
  return {x.shape(), x.shape() + x.ndim()};
}

FloatArray quantize(const FloatArray& x, const numerics::NumberFormat& format,
                    const std::string& operand, std::optional<uint64_t> seed) {
  const auto m = matrix_of(x, "x");
  const numerics::Operand role = operand_of(operand);
  if (format.rounding == numerics::Rounding::stochastic && !seed) {
    throw ConfigError("rounding 'stochastic': needs a seed (allowed: seed=INTEGER)");
  }
  numerics::Matrix result;
  {
    py::gil_scoped_release release;
    if (seed) {
      numerics::Rng rng(*seed);
      numerics::fake_quantize(m, format, role, rng, result);
    } else {
      numerics::fake_quantize(m, format, role, result);
    }
  }
  return owning_array(std::move(result), shape_of(x));
}

// Seconds per quantization of `x` in C++ alone (bench/python_bench.py).
double time_quantize(const FloatArray& x, const numerics::NumberFormat& format, int repeats) {
  const auto m = matrix_of(x, "x");
  numerics::Matrix out;
  py::gil_scoped_release release;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < repeats; ++i)
    numerics::fake_quantize(m, format, numerics::Operand::left, out);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats;
}

py::dict encode(const FloatArray& x, const numerics::NumberFormat& format,
                const std::string& operand, std::optional<uint64_t> seed) {
  const auto m = matrix_of(x, "x");
  const numerics::Operand role = operand_of(operand);
  if (format.kind != numerics::Kind::bfp) throw ConfigError("kind 'fp32': encode needs kind 'bfp'");
  if (format.rounding == numerics::Rounding::stochastic && !seed) {
    throw ConfigError("rounding 'stochastic': needs a seed (allowed: seed=INTEGER)");
  }
  numerics::BfpMatrix q;
  {
    py::gil_scoped_release release;
    if (seed) {
      numerics::Rng rng(*seed);
      numerics::quantize(m, format, role, rng, q);
    } else {
      numerics::quantize(m, format, role, q);
    }
  }
  auto ints = [](const numerics::IntMatrix& v) {
    py::array_t<int32_t> a({v.rows(), v.cols()});
    std::memcpy(a.mutable_data(), v.data(), sizeof(int32_t) * v.size());
    return a;
  };
  py::dict d;
  d["mantissas"] = ints(q.mantissas);
  d["exponents"] = ints(q.exponents);
  d["block_rows"] = q.block_rows;
  d["block_cols"] = q.block_cols;
  py::list non_finite;
  for (const numerics::NonFiniteElement& e : q.non_finite) {
    non_finite.append(py::make_tuple(e.row, e.col, e.value));
  }
  d["non_finite"] = non_finite;
  return d;
}

FloatArray gemm(const FloatArray& a, const FloatArray& b, const numerics::NumberFormat& left,
                const numerics::NumberFormat& right, int accumulator_bits,
                std::optional<uint64_t> seed) {
  if (a.ndim() != 2 || b.ndim() != 2) {
    throw ConfigError("gemm: a and b must be 2-D (a: M x K, b: K x N)");
  }
  if (a.shape(1) != b.shape(0)) {
    throw ConfigError("gemm: a is " + std::to_string(a.shape(0)) + " x " +
                      std::to_string(a.shape(1)) + " and b " + std::to_string(b.shape(0)) + " x " +
                      std::to_string(b.shape(1)) + " (allowed: a's columns equal b's rows)");
  }
  numerics::GemmFormat f{left, right, accumulator_bits};
  numerics::validate(f, "gemm");
  const bool stochastic = left.rounding == numerics::Rounding::stochastic ||
                          right.rounding == numerics::Rounding::stochastic;
  if (stochastic && !seed) {
    throw ConfigError("rounding 'stochastic': needs a seed (allowed: seed=INTEGER)");
  }
  const auto A = matrix_of(a, "a"), B = matrix_of(b, "b");
  numerics::Matrix c;
  {
    py::gil_scoped_release release;
    if (seed) {
      numerics::Rng rng(*seed);
      c = numerics::gemm(A, B, f, rng);
    } else {
      c = numerics::gemm(A, B, f);
    }
  }
  const py::ssize_t rows = c.rows(), cols = c.cols();
  return owning_array(std::move(c), {rows, cols});
}

// The td3sim command line beside this module: the build tree's, else the installed one.
std::string binary_path() {
  std::error_code ec;
  if (std::filesystem::is_regular_file(TD3SIM_BUILD_BINARY, ec)) return TD3SIM_BUILD_BINARY;
  return TD3SIM_INSTALLED_BINARY;
}

}  // namespace
}  // namespace td3sim::python

// libsystemc defines main() and leaves sc_main to the program; a Python process has none of
// its own, and Python loads extensions with RTLD_NOW. This module never starts SystemC through
// main (td3sim.estimate(engine="systemc") runs the td3sim command line).
extern "C" __attribute__((visibility("default"))) int sc_main(int, char**) {
  return 1;
}

PYBIND11_MODULE(_native, m) {
  using namespace td3sim::python;
  namespace td = td3sim;
  m.doc() = "td3sim's C++ core; use the package td3sim (docs/python.md)";
  g_main_thread =
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);
  spdlog::set_level(spdlog::level::warn);

  static py::exception<td::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const td::ConfigError& e) {
      PyErr_SetString(config_error.ptr(), e.what());
    } catch (const td::env::EnvError& e) {
      PyErr_SetString(config_error.ptr(), e.what());
    } catch (const td::RunDirInUse& e) {
      PyErr_SetString(config_error.ptr(), e.what());
    }
  });

  m.def("set_log_level", [](const std::string& level) {
    const auto l = spdlog::level::from_str(level);
    if (spdlog::level::to_string_view(l) != level) {
      throw td::ConfigError("log level '" + td::printable(level) +
                            "': not a known value (allowed: trace, debug, info, warn, error, off)");
    }
    spdlog::set_level(l);
  });
  m.def("binary_path", &binary_path);
  m.def(
      "design_misfit",
      [](const std::string& resources) {
        return td::design_misfit(nlohmann::json::parse(resources));
      },
      "the warning `estimate` gives for a report's resources: \"\" when the design fits");
  m.def("config_json", &config_json, py::arg("config"), py::arg("env"), py::arg("variant"),
        py::arg("hw"), py::arg("sets"));
  m.def("estimate_json", &estimate_json, py::arg("config"), py::arg("env"), py::arg("variant"),
        py::arg("hw"), py::arg("sets"), py::arg("iterations"), py::arg("fill"),
        py::arg("timing_only"));
  m.def("time_estimate", &time_estimate, py::arg("config"), py::arg("env"), py::arg("variant"),
        py::arg("hw"), py::arg("sets"), py::arg("iterations"), py::arg("fill"),
        py::arg("timing_only"), py::arg("repeats"));
  m.def("dse", &run_dse_from, py::arg("file"), py::arg("env"), py::arg("out"), py::arg("sets"),
        py::arg("jobs"), py::arg("fresh"), py::arg("binary"));
  m.def("gemm_cycles", &gemm_cycles, py::arg("rows"), py::arg("cols"), py::arg("m"), py::arg("k"),
        py::arg("n"), py::arg("count"), py::arg("split"), py::arg("double_buffer"),
        py::arg("pipelined_folds"), py::arg("add_latency"), py::arg("mul_latency"));
  m.def("pe_level_gemm", &pe_level_gemm, py::arg("rows"), py::arg("cols"), py::arg("double_buffer"),
        py::arg("pipelined_folds"), py::arg("add_latency"), py::arg("mul_latency"), py::arg("a"),
        py::arg("b"));

  py::class_<td::numerics::NumberFormat>(m, "NumberFormat")
      .def(py::init(&format_of), py::arg("kind") = "bfp", py::arg("mantissa_bits") = 12,
           py::arg("exponent_bits") = 8, py::arg("rounding") = "nearest_even",
           py::arg("block") = "whole", py::arg("tile") = 16)
      .def("__repr__",
           [](const td::numerics::NumberFormat& f) {
             return "NumberFormat(" + td::numerics::to_string(f) + ")";
           })
      .def("__eq__", [](const td::numerics::NumberFormat& a, const td::numerics::NumberFormat& b) {
        return a == b;
      });
  m.def("quantize", &quantize, py::arg("x"), py::arg("format"), py::arg("operand"),
        py::arg("seed"));
  m.def("encode", &encode, py::arg("x"), py::arg("format"), py::arg("operand"), py::arg("seed"));
  m.def("gemm", &gemm, py::arg("a"), py::arg("b"), py::arg("left"), py::arg("right"),
        py::arg("accumulator_bits"), py::arg("seed"));
  m.def("time_quantize", &time_quantize, py::arg("x"), py::arg("format"), py::arg("repeats"));
}
