"""``srbfdp batch``: discovery, the per-firing function, the executors and the display.

- :mod:`.discover`: the firings under a folder, each with its beside-design and a report name;
- :mod:`.firing`: :func:`~.firing.analyze_one`, the per-firing function, and the input hash;
- :mod:`.pool`: supervised worker processes (a dying worker fails only its firing);
- :mod:`.executors`: the local and dask executors over that function;
- :mod:`.run`: :func:`~.run.run_batch`, the summaries and the CI exit codes;
- :mod:`.display`: the progress bar and the table the CLI prints.
"""
