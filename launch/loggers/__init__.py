"""Loggers after Acme's `acme/utils/loggers/`: one file each behind one interface.

base.py         `Logger` (`write(stream, row)`, `close()`), `LogContext`, the streams
csv.py          `metrics/<stream>.csv`, and `read_rows`, the one reader of those files
tensorboard.py  TensorBoard events
jsonl.py        JSON lines: the smallest logger, the example to copy
wandb.py        Weights & Biases, one W&B run per seed
terminal.py     the progress bar and evaluation lines
dispatcher.py   one row to many loggers
run_loggers.py  `config.loggers` -> each seed's loggers, rows a resumed run repeats dropped
"""

from launch.loggers.base import STREAMS, LogContext, Logger
from launch.loggers.csv import read_rows
from launch.loggers.run_loggers import LOGGERS, RunLoggers, check_names

__all__ = ["LOGGERS", "STREAMS", "LogContext", "Logger", "RunLoggers", "check_names", "read_rows"]
