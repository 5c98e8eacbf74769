"""What runs many simulations: comparisons (``compare``), sweeps (``sweep``), the QoS gate
(``gate``), the plugin conformance check (``conformance``) and generated fleets
(``fleetgen``). Built on the Python API (``cohortsim.api``); the CLI and the output writers sit
above."""
