// The console output of Google Benchmark, plus the real and CPU time and the counters of every run, so a
// benchmark can print a summary with ratios after all runs. Shared by the benchmarks in bench/.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

namespace trinocular_nbv
{

class RecordingReporter : public benchmark::ConsoleReporter
{
public:
  RecordingReporter()
    : ConsoleReporter(isatty(fileno(stdout)) ? benchmark::ConsoleReporter::OO_Defaults
                                             : benchmark::ConsoleReporter::OO_Tabular)
  {
  }

  void ReportRuns(const std::vector<Run>& runs) override
  {
    for (const Run& run : runs)
    {
      if (run.run_type == Run::RT_Iteration && !run.error_occurred)
      {
        Row row;
        row.args = run.run_name.args;
        row.ms = 1e3 * run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
        row.cpu_ms = 1e3 * run.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
        for (const auto& counter : run.counters)
          row.counters[counter.first] = counter.second.value;
        rows_[run.run_name.function_name].push_back(row);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }

protected:
  /// Real time per call of one case [ms], 0 when it did not run.
  double ms(const std::string& function, const std::string& args) const { return find(function, args).ms; }
  /// CPU time per call of one case [ms] (on a shared machine the real time also counts waiting for a core).
  double cpuMs(const std::string& function, const std::string& args) const { return find(function, args).cpu_ms; }

  /// One table per benchmark: per case the time (CPU or real), its ratio to the first case, the other time,
  /// and the counters.
  void printStage(const char* title, const std::string& function, const std::vector<const char*>& counters,
                  bool by_cpu) const
  {
    const auto it = rows_.find(function);
    if (it == rows_.end() || it->second.empty())
      return;
    std::printf("\n%s\n%-48s %10s %8s %10s", title, "case", by_cpu ? "cpu ms" : "ms", "x base",
                by_cpu ? "real ms" : "cpu ms");
    for (const char* name : counters)
      std::printf(" %14s", name);
    std::printf("\n");
    const double base = by_cpu ? it->second.front().cpu_ms : it->second.front().ms;
    for (const Row& row : it->second)
    {
      const double main_ms = by_cpu ? row.cpu_ms : row.ms;
      std::printf("%-48s %10.3f %8.2f %10.3f", row.args.c_str(), main_ms, main_ms / base, by_cpu ? row.ms : row.cpu_ms);
      for (const char* name : counters)
      {
        const auto c = row.counters.find(name);
        std::printf(" %14.1f", c == row.counters.end() ? 0.0 : c->second);
      }
      std::printf("\n");
    }
  }

private:
  struct Row
  {
    std::string args;
    double ms = 0.0;
    double cpu_ms = 0.0;
    std::map<std::string, double> counters;
  };

  Row find(const std::string& function, const std::string& args) const
  {
    const auto it = rows_.find(function);
    if (it != rows_.end())
      for (const Row& row : it->second)
        if (row.args == args)
          return row;
    return Row();
  }

  std::map<std::string, std::vector<Row>> rows_;  // [function] -> runs in the order run
};

}  // namespace trinocular_nbv
