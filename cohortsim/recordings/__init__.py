"""Robot recordings in and out: ROS 2 bags (sqlite3 or MCAP storage), plain MCAP, and a CSV /
Parquet layout of the same fields (docs/recordings.md has the topics and columns).

``tables`` is the one in-memory shape: ``Tables``, a column table per kind of record. A run
folder becomes ``Tables`` (``export.tables_from_run``), ``Tables`` become a recording
(``export.write``), and a recording becomes ``Tables`` again (``read.read_recording``), which
is what ``cohortsim calibrate`` fits. The optional extra ``cohortsim[ros]`` (``rosbags``,
``mcap``, ``scipy``) is needed for bags, MCAP and the fits.
"""
