"""The results code: statistics, verdicts, tables, figures and the pages, one concept a module.

- `stats`: means, IQMs, differences and their bootstrap intervals; `verdicts`: the margin rule and how
  many seeds would decide; `comparisons`: arms against a baseline, each verdict checked for steadiness;
- `reference`: published or measured figure sets; `published`: our baseline against them;
- `tables`, `figures`: a sweep's per-task tables, aggregate and curves; `training`: the last training
  episode (the paper's metric); `learners`: what each learner logs at a budget;
- `page`: what every campaign page says of its cells; `studies/`: one module a campaign, declaring its
  cells, questions and reference set; `make`: every page and the index (`python eval/make_results.py`).
"""
