"""The SimPy kernel: world construction, frames, network, faults, telemetry and trace."""
