"""The four commands: gnt-sim, gnt-fmu, powertrain-fmu, gnt-cosim."""
