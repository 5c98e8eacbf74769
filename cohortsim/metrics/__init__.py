"""The run summary and its rich report (the streaming counters they read are the kernel's:
``cohortsim.kernel.counters``)."""
