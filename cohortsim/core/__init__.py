"""The bottom layer: infrastructure every other layer may use and that knows nothing of the
simulator. Named random streams (``rng``), writes that never leave a half-written file
(``atomic``), a process pool that stops promptly on Ctrl-C (``workers``), the one-line error
type of bad input (``errors``) and small statistics (``stats``)."""
