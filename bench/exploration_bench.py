#!/usr/bin/python3
"""Exploration benchmark (run by hand, not a test): full exploration of every shipped world with each
strategy and seed through the main job, explore_sim.launch. Writes OUTPUT/exploration.md (one row per run
and a summary per world and strategy: coverage, path length and views to 95 % coverage, localization error,
decision time) and OUTPUT/coverage_<world>.png (coverage against path length, one curve per run).

  source build/devel/setup.bash
  bench/exploration_bench.py [--worlds office simple_room] [--seeds 1 2 3] [--output DIR]

A full set takes hours: --resume takes a run's report from an earlier invocation into the same OUTPUT instead of
running it again (so separate invocations, e.g. one per world, can be merged), --report-only runs nothing and
writes the tables and plots from the reports found."""
import argparse
import glob
import json
import os
import statistics
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'scripts'))
from explore_runner import run_explore_sim  # noqa: E402

# (label, launch arguments)
STRATEGIES = [
    ('fuzzy 0.8/0.2', ['strategy:=fuzzy', 'w1:=0.8', 'w2:=0.2']),
    ('fuzzy 0.5/0.5', ['strategy:=fuzzy', 'w1:=0.5', 'w2:=0.5']),
    ('fuzzy 0.2/0.8', ['strategy:=fuzzy', 'w1:=0.2', 'w2:=0.8']),
    ('nearest frontier', ['strategy:=nearest_frontier']),
    ('gain exp(-lambda L)', ['strategy:=gain_distance']),
]


def fmt(value, pattern):
    return pattern % value if value is not None else '-'


def mean_of(reports, key):
    values = [r[key] for r in reports if r.get(key) is not None]
    return statistics.mean(values) if values else None


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    worlds_dir = os.path.join(HERE, '..', 'worlds')
    parser.add_argument('--worlds', nargs='*', default=sorted(
        os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(worlds_dir, '*.yaml'))))
    parser.add_argument('--seeds', nargs='*', type=int, default=[1, 2, 3])
    parser.add_argument('--strategies', nargs='*', default=[label for label, _ in STRATEGIES])
    parser.add_argument('--max_views', type=int, default=120)
    parser.add_argument('--timeout_s', type=float, default=3600.0)
    parser.add_argument('--output', default=os.path.join(HERE, '..', 'build', 'exploration_bench'))
    parser.add_argument('--resume', action='store_true',
                        help='take the report of a run already in OUTPUT (same world, strategy, seed) instead of '
                             'running it; a report left by an older build is taken as it is')
    parser.add_argument('--report-only', action='store_true',
                        help='run nothing: the tables and plots from the reports in OUTPUT, missing runs left out')
    options = parser.parse_args()
    options.output = os.path.abspath(options.output)

    rows = []  # (world, strategy, seed, report)
    for world in options.worlds:
        for label, args in STRATEGIES:
            if label not in options.strategies:
                continue
            for seed in options.seeds:
                name = '%s_%s_%d' % (world, label.split()[0] + ''.join(c for c in label if c.isdigit()), seed)
                run_dir = os.path.join(options.output, 'runs', name)
                world_file = os.path.abspath(os.path.join(worlds_dir, world + '.yaml'))
                report_path = os.path.join(run_dir, 'report.json')
                if options.resume or options.report_only:
                    if os.path.exists(report_path):
                        with open(report_path) as f:
                            rows.append((world, label, seed, json.load(f)))
                        continue
                    if options.report_only:
                        continue
                try:
                    report = run_explore_sim(run_dir, ['world:=' + world_file, 'mode:=full', 'seed:=%d' % seed,
                                                       'max_views:=%d' % options.max_views] + args,
                                             options.timeout_s)
                except RuntimeError as e:
                    print('FAILED %s: %s' % (name, e), flush=True)
                    continue
                print('%-14s %-20s seed %d: coverage %.3f, path %.1f m, %d views, to 95 %%: %s m, %s' % (
                    world, label, seed, report['coverage'], report['path_length_m'], report['views'],
                    fmt(report.get('path_length_to_95_m'), '%.1f'), report['reason']), flush=True)
                rows.append((world, label, seed, report))

    os.makedirs(options.output, exist_ok=True)
    lines = ['# Exploration benchmark', '',
             'Full exploration (explore_sim.launch mode:=full), seeds %s, at most %d views. Path and views to '
             '95 %%: when the map first covered 95 %% of the world\'s free cells (- : never).' % (
                 ' '.join(map(str, options.seeds)), options.max_views), '',
             '## Per world and strategy (means over the seeds that reached 95 %)', '',
             '| world | strategy | runs | reached 95 % | path to 95 % [m] | views to 95 % | final coverage | '
             'path [m] | views | loc. max error [mm] | decision [ms] |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for world in options.worlds:
        for label, _ in STRATEGIES:
            group = [r for w, s, _, r in rows if w == world and s == label]
            if not group:
                continue
            reached = [r for r in group if r.get('path_length_to_95_m') is not None]
            loc = mean_of(group, 'localization_max_error_m')
            lines.append('| %s | %s | %d | %d | %s | %s | %.3f | %.1f | %.1f | %s | %s |' % (
                world, label, len(group), len(reached), fmt(mean_of(reached, 'path_length_to_95_m'), '%.1f'),
                fmt(mean_of(reached, 'views_to_95'), '%.1f'), mean_of(group, 'coverage'),
                mean_of(group, 'path_length_m'), mean_of(group, 'views'), fmt(loc * 1e3 if loc else None, '%.1f'),
                fmt(mean_of(group, 'planning_time_ms_median'), '%.1f')))
    lines += ['', '## Every run', '',
              '| world | strategy | seed | coverage | path to 95 % [m] | path [m] | views | false free | '
              'loc. max / RMSE [mm] | decision [ms] | end |', '|---|---|---|---|---|---|---|---|---|---|---|']
    for world, label, seed, r in rows:
        lines.append('| %s | %s | %d | %.3f | %s | %.1f | %d | %.2f %% | %s / %s | %s | %s |' % (
            world, label, seed, r['coverage'], fmt(r.get('path_length_to_95_m'), '%.1f'), r['path_length_m'],
            r['views'], 100.0 * r['false_free_fraction'],
            fmt(r['localization_max_error_m'] and 1e3 * r['localization_max_error_m'], '%.1f'),
            fmt(r['localization_rmse_m'] and 1e3 * r['localization_rmse_m'], '%.1f'),
            fmt(r['planning_time_ms_median'], '%.1f'), r['reason']))
    with open(os.path.join(options.output, 'exploration.md'), 'w') as f:
        f.write('\n'.join(lines) + '\n')
    with open(os.path.join(options.output, 'exploration.json'), 'w') as f:
        json.dump([{'world': w, 'strategy': s, 'seed': k, 'report': r} for w, s, k, r in rows], f, indent=1)

    for world in options.worlds:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for k, (label, _) in enumerate(STRATEGIES):
            for j, (_, _, seed, r) in enumerate(x for x in rows if x[0] == world and x[1] == label):
                curve = r.get('coverage_curve') or []
                ax.plot([c[0] for c in curve], [c[2] for c in curve], '-', color='C%d' % k, alpha=0.8,
                        label=label if j == 0 else None)
        ax.axhline(0.95, color='grey', linestyle=':')
        ax.set_xlabel('path length [m]')
        ax.set_ylabel('coverage')
        ax.set_ylim(0.0, 1.0)
        ax.grid(True)
        ax.legend(fontsize=8)
        ax.set_title('%s: coverage against path length' % world)
        fig.savefig(os.path.join(options.output, 'coverage_%s.png' % world), dpi=100, bbox_inches='tight')
        plt.close(fig)
    print('\n'.join(lines))
    print('results: %s' % os.path.abspath(options.output))


if __name__ == '__main__':
    main()
