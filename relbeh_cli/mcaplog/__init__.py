"""MCAP logs of a run (``relbeh run --mcap``), readable by Foxglove and by ``mcap``.

:mod:`.schemas` holds the versioned JSON schemas of the channels, :mod:`.writer` writes
a log while a run goes on, :mod:`.reader` reads one back as tick records (so ``relbeh
diff`` and ``relbeh trace convert`` treat MCAP and JSON Lines alike).
"""
