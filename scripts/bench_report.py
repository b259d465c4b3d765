#!/usr/bin/python3
"""Prints the medians of Google Benchmark JSON files next to the budgets of bench/budgets.tsv."""
import argparse
import json
import sys

UNITS = {'ns': 1e-9, 'us': 1e-6, 'ms': 1e-3, 's': 1.0}


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--budgets', required=True)
    parser.add_argument('--json', help='also write the figures to this file (one JSON object per line)')
    parser.add_argument('results', nargs='+')
    args = parser.parse_args()
    budgets = {}
    with open(args.budgets) as f:
        for line in f:
            if line.startswith('#') or not line.strip():
                continue
            name, value, unit, source = (line.rstrip('\n').split('\t') + [''] * 4)[:4]
            budgets[name] = (float(value), unit, source)
    rows = []
    for path in args.results:
        with open(path) as f:
            text = f.read()
        if not text.strip():
            continue  # a bench binary whose benchmarks all missed --benchmark_filter writes nothing
        data = json.loads(text)
        for b in data.get('benchmarks', []):
            if b.get('aggregate_name') != 'median':
                continue
            name = b['run_name']
            seconds = b['real_time'] * UNITS[b['time_unit']]
            row = {'benchmark': name, 'median_s': seconds, 'cpu_median_s': b['cpu_time'] * UNITS[b['time_unit']],
                   'repetitions': b.get('repetitions')}
            for k, v in b.items():  # user counters (rates, sizes, CPU shares)
                if k not in ('name', 'run_name', 'run_type', 'repetitions', 'threads', 'aggregate_name',
                             'aggregate_unit', 'iterations', 'real_time', 'cpu_time', 'time_unit', 'family_index',
                             'per_family_instance_index', 'repetition_index', 'error_occurred', 'error_message'):
                    row[k] = v
            if name in budgets:
                value, unit, source = budgets[name]
                row['budget_s'] = value * UNITS[unit]
                row['within_budget'] = seconds <= row['budget_s']
                row['budget_source'] = source
            rows.append(row)
    out = open(args.json, 'w') if args.json else None
    for row in rows:
        line = json.dumps(row, sort_keys=True)
        print(line)
        if out:
            out.write(line + '\n')
    print('\n%-48s %12s %12s  %s' % ('benchmark', 'median', 'budget', 'verdict'))
    for row in rows:
        budget = '%.3g us' % (row['budget_s'] * 1e6) if 'budget_s' in row else '-'
        verdict = ('ok' if row['within_budget'] else 'OVER BUDGET') if 'budget_s' in row else ''
        print('%-48s %9.3f us %12s  %s' % (row['benchmark'], row['median_s'] * 1e6, budget, verdict))
    return 0


if __name__ == '__main__':
    sys.exit(main())
