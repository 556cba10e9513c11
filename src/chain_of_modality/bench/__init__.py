"""The paper's experiments as resumable benchmark runs: units, a result store, executors, tables.

``store``: the run folder (``run.json``, ``results.jsonl``, one finished unit a line);
``executor``: where units run (this process, spawned processes, Ray); ``tables``: the paper's
table layout as Markdown, terminal tables and plots; ``analysis``: Table I (``com bench analysis``).
"""

from chain_of_modality.bench.analysis import AnalysisBench, Row, default_tasks
from chain_of_modality.bench.executor import Executor, Unit, make_executor, run_bench, run_units
from chain_of_modality.bench.store import BenchError, BenchRun, ResultStore

__all__ = [
    "AnalysisBench",
    "BenchError",
    "BenchRun",
    "Executor",
    "ResultStore",
    "Row",
    "Unit",
    "default_tasks",
    "make_executor",
    "run_bench",
    "run_units",
]
