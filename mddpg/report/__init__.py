"""``mddpg-report``: a statistical report of training runs, with the paper's claims tested.

From run folders (``mddpg-train`` runs, sweeps, parallel-seed runs) to one report folder:
``index.html`` (self-contained), ``report.md``, figures and CSVs. The modules, in the order the
data flows:

- :mod:`~mddpg.report.discovery`: which folders are runs, what each holds (or why it is skipped)
- :mod:`~mddpg.report.variants`: runs grouped into variants (equal configs but the seed), labels
- :mod:`~mddpg.report.scores`: one score per run and metric
- :mod:`~mddpg.report.stats`: IQM, intervals, differences, probability of improvement (rliable)
- :mod:`~mddpg.report.claims`: the claims file (YAML) and its schema
- :mod:`~mddpg.report.verdicts`: claims tested against the variants, the verdict rule
- :mod:`~mddpg.report.performance`: the final-performance and test-episode tables' numbers
- :mod:`~mddpg.report.figures`: learning curves with bands, force traces
- :mod:`~mddpg.report.tables`, :mod:`~mddpg.report.document`: tables as shown and as CSV
- :mod:`~mddpg.report.provenance`: version, machine, times
- :mod:`~mddpg.report.build`: all of it into a report folder and a document
- :mod:`~mddpg.report.html`, :mod:`~mddpg.report.markdown`: the document rendered
- :mod:`~mddpg.report.app`: the Hydra command

Needs the ``report`` extra (``pip install "mddpg[report]"``: rliable and the versions of arch
and pandas it works with).
"""
