"""The live view of a running simulation (``relbeh run SCENARIO --live``).

:mod:`.session` paces the run and holds what the page shows (pause, step, speed,
breakpoints); :mod:`.server` serves the page and streams it as server-sent events, on
127.0.0.1 unless told otherwise, refusing control requests without the run's token or
from another origin. The page's drawing code is the replay's (``render/assets``).
"""
