"""Recording file formats: rosbag2 (sqlite3 or MCAP), plain MCAP and the CSV / Parquet layout,
decoded to and from column ``Tables`` (``tables``, ``read``). A layer of its own just above
``core``, so that the scenario's loader can read a recorded trace and the exporters
(``cohortsim.recordings``) and the calibration can build on the same tables."""
