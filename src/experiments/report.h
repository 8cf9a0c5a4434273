#pragma once
// `td3sim report RUNS --out DIR`: the learning-performance tables (the paper's Tables I and II)
// from the runs under RUNS, laid out as a sweep leaves them (<env>/<variant>/seed<k>/), beside
// the paper's values (configs/paper/tables.yaml). Each cell: the mean ± sample standard
// deviation over seeds of the learning performance (summary.json: the max over evaluations of
// the mean return) and the % change against TD3-ori of the same source. Works on partial
// results: missing cells are "–", and every run counted is listed in the CSV. Below the table,
// its statistics (experiments/statistics.h): per cell the learning and final performance (the mean
// of the last 5 evaluations) with 95% bootstrap intervals over seeds, the change against TD3-ori
// with its interval, and the verdict on the paper's change (agrees, contradicts, inconclusive),
// and beside them the same change with the seeds paired (a secondary analysis); per variant the
// same for the change averaged over robots. Runs are taken in seed order, so the intervals do
// not depend on the order a file system lists directories in.
// Writes DIR/<table>.md, DIR/<table>.csv and DIR/<table>_stats.csv for each table.

#include <string>
#include <vector>

namespace td3sim {

struct ReportResult {
  int runs = 0;                      // run directories with a learning performance
  std::vector<std::string> written;  // files
};

ReportResult write_learning_report(const std::string& runs_dir, const std::string& out_dir,
                                   const std::string& paper_file);

// The PyTorch peer's rate on this machine, for Table III's CPU baseline.
struct TorchPeer {
  double iterations_per_s = 0;  // training iterations/s at batch 256, no env step; 0: none
  std::string how;              // where the figure comes from, for the table's note
};

// Measures the peer now: `script` (bench/torch_td3.py) at Hopper's shapes on random replay data,
// `iterations` timed after a few untimed ones, at one and at two threads (the faster kept), with
// OpenBLAS's AVX-512 kernels where this CPU has them, as bench/compare_torch.sh runs it. Throws
// ConfigError when /usr/bin/python3 cannot run it (no torch: tools/setup.sh --bench).
TorchPeer measure_torch_peer(const std::string& script, int iterations);

// Tables III and IV: every design of the paper file's table3/table4 `variants` (the calibrated
// accelerator configs configs/hw/u50/<design>.yaml and their agent variants), estimated through
// the model by `binary` (one child `estimate` each, `iterations` full iterations on Hopper), beside
// the paper's values and its CPU and GPU columns. This machine's CPU baseline, when
// `cpu_iterations` > 0: the fp32 golden agent's FIPS per CPU second over that many iterations,
// which the TD3-ori estimate measures, with its conditions in DIR/this_cpu.json; and the PyTorch
// peer's training iterations/s when `torch` has one.
// Writes DIR/table3.md, .csv and DIR/table4.md, .csv.
ReportResult write_hardware_report(const std::string& out_dir, const std::string& paper_file,
                                   const std::string& binary, int iterations, int cpu_iterations,
                                   const TorchPeer& torch);

}  // namespace td3sim
