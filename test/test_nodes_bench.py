"""``turtle-kick bench --section nodes`` runs (quick) and reports its numbers."""
import json


def test_nodes_bench_reports_latency_echo_and_idle_cpu(run_cli):
    out = run_cli.subprocess('bench', '--section', 'nodes', '--quick', '--json', check=True)
    results = {r['name']: r for r in json.loads(out.stdout)['results']}
    assert len(results) == 10 and all(r['section'] == 'nodes' for r in results.values())
    median, p99, echo_median, echo_p99, single, single_p99, ratio, air_median, air_p99, cpu = (
        results.values())
    assert 0 < median['value'] <= p99['value'] < 1000 and median['unit'] == 'ms'
    assert 0 < air_median['value'] <= air_p99['value'] < 1000 and 'air' in air_median['name']
    assert 0 < echo_median['value'] <= echo_p99['value'] < 1000 and 'echo' in echo_median['name']
    assert 0 < single['value'] <= single_p99['value'] < 1000 and 'Single' in single['name']
    assert ratio['value'] == median['value'] / echo_median['value']
    assert 0 < cpu['value'] < 100
