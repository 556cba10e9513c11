"""Self-contained HTML reports of a ``com run`` result folder and of benchmark runs."""

from chain_of_modality.report.bench import BENCH_FILES, write_bench_report
from chain_of_modality.report.run import RUN_FILES, write_run_report

__all__ = ["BENCH_FILES", "RUN_FILES", "write_bench_report", "write_run_report"]
