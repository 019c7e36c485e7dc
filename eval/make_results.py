"""Writes every results page from the committed logs: RESULTS.md (the index) and docs/results/*.md.

python eval/make_results.py
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.results.make import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
