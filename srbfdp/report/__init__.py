"""Report writers: tables, plots, ``summary.json`` and ``index.html`` of every command, built from
their result objects and written atomically (:mod:`.writer`). Importing this package loads no
plotting library; :mod:`.plots` does, when a figure is drawn.
"""
