"""Test-time cross-checks (the sympy derivation of the GNT equations); never shipped in an FMU."""
