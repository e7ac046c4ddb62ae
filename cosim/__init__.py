"""Co-simulation of the system: driver, powertrain and vehicle (work in progress, issue 5)."""
