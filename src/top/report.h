#pragma once
// `td3sim report RUNS --out DIR`: the learning-performance tables (the paper's Tables I and II)
// from the runs under RUNS, laid out as a sweep leaves them (<env>/<variant>/seed<k>/), beside
// the paper's values (configs/paper/tables.yaml). Each cell: the mean ± sample standard
// deviation over seeds of the learning performance (summary.json: the max over evaluations of
// the mean return) and the % change against TD3-ori of the same source. Works on partial
// results: missing cells are "–", and every run counted is listed in the CSV.
// Writes DIR/<table>.md and DIR/<table>.csv for each table.

#include <string>
#include <vector>

namespace td3sim {

struct ReportResult {
  int runs = 0;                      // run directories with a learning performance
  std::vector<std::string> written;  // files
};

ReportResult write_learning_report(const std::string& runs_dir, const std::string& out_dir,
                                   const std::string& paper_file);

}  // namespace td3sim
