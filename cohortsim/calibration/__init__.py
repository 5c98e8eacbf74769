"""Fitting a device profile (and the radio's parameters) to a robot's recordings.

``fits`` holds the estimators, each returning numbers with 95 % confidence intervals and a
goodness of fit; ``fit_profile`` applies them to one device of a recording and builds the new
profile through the ``DeviceProfile`` schema; ``report`` writes the report, the figures and
the files (``cohortsim calibrate``).
"""
